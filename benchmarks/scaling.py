"""Cost of the couplings with many cells (issue "many cells"): the large-step schemes against
explicit Euler, and their growth with the number of cells.

1. ``scene``: the §4.3 scene of Figs 4.7-4.8, eight s* = 0.481 cells in 80 x 10 um at 64 points
   per 10 um, Poiseuille at u_max = 2 cm/s, stationary Stokes.  Explicit Euler at half its step
   limit (fem_rbc.stability.explicit_dt_for_case), ``implicit`` (dense mobility) and ``krylov``
   (GMRES on fast solves) at 3.125 us (0.025 wall strain per step, the §4.3 runs' step).  Each
   scheme keeps its fastest block of steps, the blocks alternating between the schemes; the
   figure that matters is the wall time per simulated microsecond, and its ratio to explicit's.
2. ``cells``: the same cells at 10 um spacing in channels of proportional length (1, 2, 4, 8, 16
   cells: 10 ... 160 um), ``implicit`` and ``krylov`` at 3.125 us: seconds per step and per unit
   wall strain, GMRES iterations, peak memory of the process so far.

    python benchmarks/scaling.py | tee benchmarks/results/scaling.jsonl
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from particles import Stepper, meta  # noqa: E402

from fem_rbc import config as cfgmod  # noqa: E402
from fem_rbc.stability import explicit_dt_for_case  # noqa: E402

DT_LARGE_MS = 3.125e-3
WALL_STRAIN_RATE = 4 * 2.0e-2 / 10e-6 * 1e-6  # 4 u_max / H, per us (u_max 2 cm/s, H 10 um)


def scene(n_cells: int, scheme: str, dt_ms: float, ppu: int = 64) -> dict:
    cells = [{"s_star": 0.481, "center_um": [5.0 + 10.0 * k, 5.25 if k % 2 == 0 else 4.75],
              "angle_deg": 90.0} for k in range(n_cells)]
    return {"name": f"scaling_{n_cells}",
            "channel": {"length_um": 10.0 * n_cells, "height_um": 10.0, "points_per_10um": ppu},
            "flow": {"model": "stokes", "drive": "poiseuille", "u_max_cm_s": 2.0},
            "ib": {"scheme": scheme}, "output": {"fields": False},
            "time": {"dt_ms": dt_ms, "end_time_ms": 1e3}, "cells": cells}


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _blocks(steppers: dict, sizes: dict, rounds: int) -> dict:
    """Fastest seconds per step of each stepper over ``rounds`` alternating blocks."""
    best = {k: float("inf") for k in steppers}
    for _ in range(rounds):
        for k, st in steppers.items():
            best[k] = min(best[k], st.block(sizes[k]))
    return best


def scene_costs(rounds: int) -> list[dict]:
    dt_explicit = 0.5 * explicit_dt_for_case(cfgmod.from_dict(scene(8, "euler", 1e-5))) * 1e-3
    dts = {"euler": dt_explicit, "implicit": DT_LARGE_MS, "krylov": DT_LARGE_MS}
    steppers = {k: Stepper(scene(8, k, dt)) for k, dt in dts.items()}
    best = _blocks(steppers, {"euler": 50, "implicit": 3, "krylov": 5}, rounds)
    per_us = {k: best[k] / (dts[k] * 1e3) for k in steppers}
    out = []
    for k, st in steppers.items():
        row = {"bench": "scene", "scheme": k, "cells": 8, "grid": "80x10/64",
               "dt_us": dts[k] * 1e3, "s_per_step": best[k], "s_per_us": per_us[k],
               "explicit_over_this_per_us": per_us["euler"] / per_us[k],
               "parts": st.timer.per_step(st.steps)}
        if k == "krylov":
            row["gmres_iterations_per_step"] = st.coupling.total_iterations / st.steps
            row["solves_per_step"] = st.coupling.solves / st.steps
        out.append(row)
    return out


def cell_costs(counts: tuple[int, ...], rounds: int) -> list[dict]:
    out = []
    for n in counts:
        schemes = ("implicit", "krylov") if n <= 8 else ("krylov",)
        steppers = {k: Stepper(scene(n, k, DT_LARGE_MS)) for k in schemes}
        best = _blocks(steppers, {"implicit": 2, "krylov": 3}, rounds)
        for k, st in steppers.items():
            row = {"bench": "cells", "scheme": k, "cells": n, "grid": f"{10 * n}x10/64",
                   "markers": len(st.state.bodies.markers), "dt_us": DT_LARGE_MS * 1e3,
                   "s_per_step": best[k],
                   "s_per_unit_strain": best[k] / (DT_LARGE_MS * 1e3 * WALL_STRAIN_RATE),
                   "maxrss_mb": _maxrss_mb(), "parts": st.timer.per_step(st.steps)}
            if k == "krylov":
                row["gmres_iterations_per_step"] = st.coupling.total_iterations / st.steps
            out.append(row)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cells", type=int, nargs="*", default=[1, 2, 4, 8, 16])
    ap.add_argument("--skip-scene", action="store_true")
    args = ap.parse_args()
    m = meta()
    rows = [] if args.skip_scene else scene_costs(args.rounds)
    for row in rows:
        print(json.dumps({**m, **row}), flush=True)
    for row in cell_costs(tuple(args.cells), args.rounds):
        print(json.dumps({**m, **row}), flush=True)


if __name__ == "__main__":
    main()
