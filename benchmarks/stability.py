"""Largest stable time step of the explicit IB coupling (bisection), and the implicit scheme
beyond it, for the §3.1 shear cell (s* = 0.7, 500/s, Ca = 0.455, R0/w = 0.4).

A trial is stable if `steps` steps (and at least 0.02 strain) run without a guard firing
(NaN, spring strain > 0.5, area change > 5 %, wall contact).  One JSON line per result.

    python benchmarks/stability.py [--ppu 40 80] [--steps 1000]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import time

import numpy as np

from fem_rbc import units
from fem_rbc.flow.spaces import make_spaces
from fem_rbc.flow.stokes import StokesParams, StokesSolver
from fem_rbc.grid import ChannelGrid
from fem_rbc.membrane import diagnostics as dg
from fem_rbc.membrane import shapes
from fem_rbc.stepper import CellState, Guards, IBStepper, UnstableError

SHEAR = 5e-4
L, H = 28.0, 14.0


def setup(ppu: int, element: str = "taylor_hood"):
    sp_ = make_spaces(ChannelGrid(L, H, ppu), element)
    Uw = units.couette_wall_speed(SHEAR, H)
    return StokesSolver(sp_, StokesParams(mu=1.2, u_bottom=-Uw, u_top=Uw))


def cell():
    k = units.dissertation_membrane_constants()
    X = shapes.place(shapes.reference_shape(0.7), (L / 2, H / 2), 30.0)[None]
    return CellState(X, shapes.reference_params(0.7, k_b=k.k_b, k_l=k.k_l, k_s=k.k_s))


def trial(stokes, dt, n_steps, scheme="euler", kernel="peskin4"):
    st = IBStepper(stokes, dt, kernel=kernel, scheme=scheme,
                   guards=Guards(0.5, 0.05, stokes.spaces.grid.h))
    c = cell()
    flow = st.initial_flow(c)
    t0 = time.perf_counter()
    try:
        for _ in range(n_steps):
            flow, c = st.step(flow, c)
    except UnstableError as exc:
        return False, exc.cause, time.perf_counter() - t0, None
    return True, "", time.perf_counter() - t0, float(dg.inclination_deg(c.X[0]))


def meta():
    return {"machine": f"{platform.machine()} {os.cpu_count()} cpu", "date":
            datetime.date.today().isoformat(), "loadavg_1min": os.getloadavg()[0]}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--ppu", type=int, nargs="+", default=[40, 80])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--kernels", nargs="+", default=["peskin4", "roma3"])
    args = ap.parse_args(argv)
    for ppu in args.ppu:
        stokes = setup(ppu)
        h = 10.0 / ppu
        for kernel in args.kernels:
            lo, hi = 0.005, 0.2  # us
            assert trial(stokes, lo, args.steps, kernel=kernel)[0], "lower bracket unstable"
            cause_hi = trial(stokes, hi, args.steps, kernel=kernel)[1]
            for _ in range(7):
                mid = np.sqrt(lo * hi)
                ok, cause, _, _ = trial(stokes, mid, args.steps, kernel=kernel)
                if ok:
                    lo = mid
                else:
                    hi, cause_hi = mid, cause
            print(json.dumps({"benchmark": "explicit_stability", "scheme": "euler",
                              "kernel": kernel, "points_per_10um": ppu, "h_um": h,
                              "dt_max_us": lo, "dt_unstable_us": hi, "failure": cause_hi,
                              "dissertation_dt_us": 0.01, "steps_per_trial": args.steps,
                              **meta()}), flush=True)
        # the implicit scheme: stable far beyond; where does it fail?
        for dt in (0.2, 2.0, 5.0, 10.0, 20.0, 50.0):
            n = max(10, int(round(20.0 / dt)))  # >= 20 us
            ok, cause, wall, theta = trial(stokes, dt, n, scheme="implicit")
            print(json.dumps({"benchmark": "implicit_stability", "scheme": "implicit",
                              "points_per_10um": ppu, "dt_us": dt, "strain_per_step": dt * SHEAR,
                              "steps": n, "stable": ok, "failure": cause, "theta_deg": theta,
                              "wall_s": wall, **meta()}), flush=True)


if __name__ == "__main__":
    main()
