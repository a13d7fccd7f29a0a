"""Largest stable time step of the explicit IB coupling (bisection), for the §3.1 shear cell
(s* = 0.7, centre (14, 7) um, 30 deg, 500/s, channel 28 x 14 um, Ca = 0.455 at 1 k_b), through
the public API: a config dict and fem_rbc.run.run_case.

A trial is one run_case with ib.scheme euler for max(--steps, --min-strain / shear rate / dt)
steps in a temporary folder (output.fields false).  Two limits are bisected per setting:

* ``guards``: the trial counts as stable iff its status is not "unstable" (a guard fired: NaN,
  spring strain > 0.5, area change > 5 %, wall contact);
* ``smooth``: in addition the largest spring strain (cells.csv, every 20 steps) grows by less
  than --smooth-strain (0.2 %) above its initial value (the prestress of the reference shape:
  8e-5 at 1 k_b, 8e-3 at 100 k_b; the shear changes it by ~1e-5 in these runs).  Just above the
  linear limit 2/rho(M K) the flip mode grows and saturates at 5-20 % strain without tripping
  a guard, so this is the limit that fem_rbc.stability.explicit_dt_estimate predicts.

Bisection is geometric until hi/lo < 1 + --tol; the bracket starts from the estimate and is
widened until one stable and one unstable trial bound it (the result does not depend on the
start).  One JSON line per limit on stdout, with the estimate and the ratio estimate/limit.

    python benchmarks/stability.py [--ppu 40 80] [--kernels peskin4 roma3]
        [--stiffness 1:1:1 10:1:1 100:1:1] [--criteria smooth guards] [--implicit]
        >> benchmarks/results/stability.jsonl

--stiffness takes k_b:k_l:k_s multiples of the dissertation's constants.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import datetime
import io
import json
import math
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from fem_rbc import config
from fem_rbc.run import run_case
from fem_rbc.stability import explicit_dt_for_case

SHEAR_PER_S = 500.0
SHEAR = SHEAR_PER_S * 1e-6  # per us


def case_dict(dt_us: float, n_steps: int, ppu: int, kernel: str, mult: tuple[float, ...],
              scheme: str = "euler", channel: tuple[float, float] = (28.0, 14.0),
              output_every: int = 20) -> dict:
    """The §3.1 shear cell as a case dict (times in ms, as case files have them)."""
    L, H = channel
    kb, kl, ks = mult
    return {
        "name": "stability",
        "channel": {"length_um": L, "height_um": H, "points_per_10um": ppu},
        "fluid": {"density_g_cm3": 1.0, "viscosity_g_cm_s": 0.012},
        "flow": {"model": "stokes", "drive": "shear", "shear_rate_per_s": SHEAR_PER_S},
        "ib": {"kernel": kernel, "scheme": scheme},
        "time": {"dt_ms": dt_us * 1e-3, "end_time_ms": n_steps * dt_us * 1e-3,
                 "output_every": min(output_every, n_steps), "checkpoint_every": 10**9},
        "output": {"fields": False},
        "cells": [{"s_star": 0.7, "center_um": [L / 2, H / 2], "angle_deg": 30.0,
                   "k_b_multiple": kb, "k_l_multiple": kl, "k_s_multiple": ks}],
    }


def strain_growth(folder: Path) -> tuple[float, float]:
    """(initial, largest - initial) of the largest spring strain, over the rows of cells.csv."""
    with (folder / "cells.csv").open() as fh:
        strain = [float(r["max_strain"]) for r in csv.DictReader(fh)]
    return strain[0], max(strain) - strain[0]


def trial(dt_us: float, n_steps: int, **kw) -> dict:
    """One run_case; returns status, guard message, spring strain growth, steps, wall time."""
    cfg = config.from_dict(case_dict(dt_us, n_steps, **kw))
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        out = Path(tmp) / "run"
        res = run_case(cfg, out, mode="new")
        strain0, growth = strain_growth(out)
    return {"status": res.status, "message": res.message, "strain0": strain0, "growth": growth,
            "steps": res.summary.get("steps"), "wall_s": time.perf_counter() - t0}


def guard_text(r: dict) -> str:
    """The guard's own words from a trial's message (without run_case's advice)."""
    return r["message"].split(". Likely cause")[0]


def n_steps_for(dt_us: float, steps: int, min_strain: float) -> int:
    return max(steps, math.ceil(min_strain / (SHEAR * dt_us)))


def bisect(ok: Callable[[dict], bool], known: dict[float, dict], guess: float, tol: float,
           run: Callable[[float], None]) -> tuple[float, float]:
    """(lo, hi): ok(known[lo]) and not ok(known[hi]), hi/lo < 1 + tol; `run(dt)` adds trials."""
    def bounds() -> tuple[float | None, float | None]:
        good = [d for d, r in known.items() if ok(r)]
        bad = [d for d, r in known.items() if not ok(r)]
        return (max(good) if good else None), (min(bad) if bad else None)

    lo, hi = bounds()
    for _ in range(12):  # widen the bracket by 1.5x steps (1.5^12 = 130x)
        if lo is not None and hi is not None:
            break
        run(hi / 1.5 if lo is None and hi is not None else lo * 1.5 if lo is not None
            else guess)
        lo, hi = bounds()
    else:
        raise RuntimeError(f"no bracket within 130x of {guess:.3g} us: {sorted(known)}")
    while hi / lo > 1 + tol:
        run(math.sqrt(lo * hi))
        lo, hi = bounds()
    return lo, hi


def meta() -> dict:
    return {"machine": f"{platform.machine()} {os.cpu_count()} cpu", "date":
            datetime.date.today().isoformat(), "loadavg_1min": os.getloadavg()[0]}


def explicit_limits(ppu: int, kernel: str, mult: tuple[float, ...],
                    args: argparse.Namespace) -> None:
    kw = {"ppu": ppu, "kernel": kernel, "mult": mult, "channel": tuple(args.channel)}
    est = explicit_dt_for_case(config.from_dict(case_dict(0.01, 1, **kw)))
    known: dict[float, dict] = {}

    def run(dt: float) -> None:
        r = trial(dt, n_steps_for(dt, args.steps, args.min_strain), **kw)
        known[dt] = r
        print(f"# ppu {ppu} {kernel} {mult} dt {dt:.5g}: {r['status']}, strain "
              f"{r['strain0']:.3g} + {r['growth']:.3g} ({r['steps']} steps, {r['wall_s']:.0f} s)",
              file=sys.stderr, flush=True)

    criteria = {"smooth": lambda r: r["status"] != "unstable"
                and r["growth"] < args.smooth_strain,
                "guards": lambda r: r["status"] != "unstable"}
    for name in args.criteria:
        lo, hi = bisect(criteria[name], known, est, args.tol, run)
        print(json.dumps({
            "benchmark": "explicit_stability", "criterion": name, "scheme": "euler",
            "kernel": kernel, "element": "taylor_hood", "points_per_10um": ppu, "h_um": 10 / ppu,
            "k_b_multiple": mult[0], "k_l_multiple": mult[1], "k_s_multiple": mult[2],
            "dt_max_us": lo, "dt_unstable_us": hi, "failure": guard_text(known[hi]),
            "initial_strain": known[lo]["strain0"],
            "strain_growth_at_dt_max": known[lo]["growth"],
            "strain_growth_at_dt_unstable": known[hi]["growth"],
            "smooth_strain": args.smooth_strain if name == "smooth" else None,
            "estimate_us": est, "estimate_over_dt_max": est / lo,
            "steps_per_trial_min": args.steps, "min_strain": args.min_strain,
            "trials": len(known), "dissertation_dt_us": 0.01, **meta()}), flush=True)


def implicit_runs(ppu: int, args: argparse.Namespace) -> None:
    """The linearly implicit scheme: stable far beyond the explicit limit; where does it fail?"""
    for dt in (0.2, 2.0, 5.0, 10.0, 20.0, 50.0):
        n = max(10, int(round(20.0 / dt)))  # >= 20 us
        r = trial(dt, n, ppu=ppu, kernel="peskin4", mult=(1.0, 1.0, 1.0), scheme="implicit",
                  channel=tuple(args.channel), output_every=n)
        print(json.dumps({"benchmark": "implicit_stability", "scheme": "implicit",
                          "points_per_10um": ppu, "dt_us": dt, "strain_per_step": dt * SHEAR,
                          "steps": n, "stable": r["status"] != "unstable",
                          "failure": guard_text(r), "wall_s": r["wall_s"], **meta()}),
              flush=True)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ppu", type=int, nargs="+", default=[40])
    ap.add_argument("--kernels", nargs="+", default=["peskin4"])
    ap.add_argument("--stiffness", nargs="+", default=["1:1:1"],
                    help="k_b:k_l:k_s multiples, e.g. 10:1:1 100:1:1 1:10:1")
    ap.add_argument("--criteria", nargs="+", default=["smooth", "guards"],
                    choices=["smooth", "guards"])
    ap.add_argument("--steps", type=int, default=1000, help="at least this many steps a trial")
    ap.add_argument("--min-strain", type=float, default=0.02, help="and at least this strain")
    ap.add_argument("--smooth-strain", type=float, default=2e-3)
    ap.add_argument("--tol", type=float, default=0.02, help="bisect until hi/lo < 1 + tol")
    ap.add_argument("--channel", type=float, nargs=2, default=[28.0, 14.0], metavar=("L", "H"))
    ap.add_argument("--implicit", action="store_true", help="also the implicit-scheme runs")
    args = ap.parse_args(argv)
    for ppu in args.ppu:
        for kernel in args.kernels:
            for s in args.stiffness:
                mult = tuple(float(v) for v in s.split(":"))
                if len(mult) != 3:
                    ap.error(f"--stiffness {s}: expected k_b:k_l:k_s")
                explicit_limits(ppu, kernel, mult, args)
        if args.implicit:
            implicit_runs(ppu, args)


if __name__ == "__main__":
    main()
