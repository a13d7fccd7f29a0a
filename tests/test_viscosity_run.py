"""The viscosity contrast end to end (fem_rbc.run): a cell with a viscous cytoplasm in shear
under the large-step coupling (constant_lhs, scheme 2.77), its angle against lambda = 1, and
the step limit the lagged contrast brings (§5.3), caught by the guards."""

from __future__ import annotations

import io

import numpy as np
import pytest

from fem_rbc import config as cfgmod
from fem_rbc.io.checkpoint import load_checkpoint
from fem_rbc.run import run_case

SHEAR = {
    "name": "contrast",
    "channel": {"length_um": 28.0, "height_um": 14.0, "points_per_10um": 40},
    "flow": {"model": "stokes", "drive": "shear", "shear_rate_per_s": 500.0},
    "ib": {"scheme": "implicit"},
    "output": {"fields": False},
    "cells": [{"s_star": 0.7, "center_um": [14.0, 7.0], "angle_deg": 30.0}],
}


def _run(folder, lam: float, dt_us: float, end_ms: float):
    data = dict(SHEAR, fluid={"viscosity_ratio": lam},
                time={"dt_ms": dt_us * 1e-3, "end_time_ms": end_ms, "output_every": 5,
                      "checkpoint_every": 5})
    return run_case(cfgmod.from_dict(data), folder, "overwrite", stream=io.StringIO())


@pytest.mark.parametrize("lam", [1.0, 5.0])
def test_large_steps_hold_until_the_contrast_edge(comm_tmp, lam):
    """80 us steps (0.04 strain) run 6 ms at lambda = 1 and 5; 160 us runs at lambda = 1
    (measured: 6 ms) but not at 5, where the lagged contrast (applied with the mobility of the
    mu_in operator) over-shoots within 20 of the run's 37 steps (measured: step 10, |u| 3.5x the
    guard; step 5 when the step took two flow solves) and the
    run stops cleanly: status unstable, the guard and dt named, the last good state kept."""
    assert _run(comm_tmp / "ok", lam, 80.0, 6.0).status == "finished"
    res = _run(comm_tmp / "edge", lam, 160.0, 6.0)
    if lam == 1.0:
        assert res.status == "finished"
        return
    assert res.status == "unstable" and "reduce time.dt_ms" in res.message
    failed = int(res.message.split("step ")[1].split(",")[0])
    assert 0 < failed <= 20 and res.summary["steps"] == failed - 1
    ck = load_checkpoint(comm_tmp / "edge" / "checkpoint.npz")
    assert np.isfinite(ck["X"]).all() and np.isfinite(ck["u"]).all()


def test_resume_of_a_contrast_run_is_exact(comm_tmp):
    """constant_lhs carries the lagged velocity even in stationary Stokes: it is in the
    checkpoint, so 40 steps run as 20 + a resumed 20 end where 40 in one go do (1e-12)."""
    def cfg(steps: int):
        return cfgmod.from_dict(dict(SHEAR, fluid={"viscosity_ratio": 5.0},
                                     time={"dt_ms": 0.02, "end_time_ms": 0.02 * steps,
                                           "output_every": 10, "checkpoint_every": 20}))

    whole = run_case(cfg(40), comm_tmp / "whole", "overwrite", stream=io.StringIO())
    run_case(cfg(20), comm_tmp / "split", "overwrite", stream=io.StringIO())
    split = run_case(cfg(40), comm_tmp / "split", "resume", stream=io.StringIO())
    assert whole.status == split.status == "finished"
    a = load_checkpoint(comm_tmp / "whole" / "checkpoint.npz")
    b = load_checkpoint(comm_tmp / "split" / "checkpoint.npz")
    assert int(a["step"]) == int(b["step"]) == 40
    assert np.abs(a["X"] - b["X"]).max() < 1e-12 and np.abs(a["u"] - b["u"]).max() < 1e-12
