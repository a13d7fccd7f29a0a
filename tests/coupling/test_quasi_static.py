"""The one-solve step of a quasi-static flow model (fem_rbc.coupling.implicit, FlowTraits
.quasi_static: stationary Stokes with the lagged contrast of scheme 2.77): the markers move
with the last field less the bodies' own response, (I - dt M K) U = J u^n, instead of the
cell-free solve of the step.  Against that two-solve step: equal from a fixed point, apart at
first order in dt along a run, and the same under krylov."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from mpi4py import MPI

from fem_rbc import config as cfgmod
from fem_rbc import scene
from fem_rbc.run import build
from fem_rbc.timing import Timer

CASE = {
    "name": "quasi_static",
    "channel": {"length_um": 20.0, "height_um": 12.0, "points_per_10um": 30},
    "flow": {"model": "stokes", "drive": "shear", "shear_rate_per_s": 500.0},
    "fluid": {"viscosity_ratio": 5.0},
    "cells": [{"s_star": 0.7, "center_um": [10.0, 6.0], "angle_deg": 30.0}],
}


def _coupling(scheme: str, dt_us: float, one_solve: bool):
    """(coupling, flow state, bodies) of CASE; ``one_solve`` False forces the two-solve step."""
    cfg = cfgmod.from_dict(dict(CASE, ib={"scheme": scheme},
                                time={"dt_ms": dt_us * 1e-3, "end_time_ms": 1.0}))
    timer = Timer()
    b = build(cfg, scene.physics(cfg), scene.build_cells(cfg), MPI.COMM_WORLD, timer)
    cp = b.coupling
    assert cp.flow.traits.quasi_static
    if not one_solve:
        cp.flow.traits = dataclasses.replace(cp.flow.traits, quasi_static=False)
    return cp, cp.initial_flow(b.bodies), b.bodies


def _march(cp, state, bodies, n: int):
    for _ in range(n):
        state, bodies = cp.step(state, bodies)
    return state, bodies


def test_one_solve_step_equals_the_two_solve_step_from_a_fixed_point():
    """The initial field is the lag's fixed point for X^0 (converged to 1e-10), so the last
    field less M F is the cell-free flow: the first steps agree to 1e-8 of the displacement;
    and a step costs one flow solve instead of two."""
    one, s1, b1 = _coupling("implicit", 5.0, True)
    two, s2, b2 = _coupling("implicit", 5.0, False)
    X0 = b1.markers
    _, m1 = one.step(s1, b1)
    _, m2 = two.step(s2, b2)
    move = np.abs(m2.markers - X0).max()
    assert move > 1e-4
    assert np.abs(m1.markers - m2.markers).max() <= 1e-8 * move
    calls = []
    solve = one.flow.solver.solve
    one.flow.solver.solve = lambda *a: calls.append(1) or solve(*a)
    one.step(s1, b1)
    assert len(calls) == 1


def test_the_extra_lag_is_first_order_in_dt():
    """Along a run (0.1 strain) the two steps part only by the extra step of lag: halving dt
    halves the gap in the markers (ratio 1.6-2.5; measured about 2)."""
    gaps = []
    for dt_us in (10.0, 5.0):
        n = int(round(200.0 / dt_us))
        ends = [_march(*_coupling("implicit", dt_us, flag), n)[1].markers for flag in (True, False)]
        gaps.append(np.abs(ends[0] - ends[1]).max())
    assert gaps[1] > 0
    assert 1.6 <= gaps[0] / gaps[1] <= 2.5


@pytest.mark.parametrize("scheme", ["krylov"])
def test_krylov_takes_the_same_one_solve_step(scheme):
    """krylov solves the same system (one cell: its preconditioner is exact): 20 steps end
    where implicit's do, to 1e-9 of the motion."""
    a = _march(*_coupling(scheme, 5.0, True), 20)[1].markers
    ref_cp, ref_state, ref_b = _coupling("implicit", 5.0, True)
    X0 = ref_b.markers
    b = _march(ref_cp, ref_state, ref_b, 20)[1].markers
    assert np.abs(a - b).max() <= 1e-9 * np.abs(b - X0).max()
