"""Cost of the couplings with many cells (issue "many cells"): the large-step schemes against
explicit Euler, and their growth with the number of cells.

1. ``scene``: the §4.3 scene of Figs 4.7-4.8, eight s* = 0.481 cells in 80 x 10 um at 64 points
   per 10 um, Poiseuille at u_max = 2 cm/s, stationary Stokes.  Explicit Euler at half its step
   limit (fem_rbc.stability.explicit_dt_for_case), ``implicit`` (dense mobility) and ``krylov``
   (GMRES on fast solves) at 3.125 us (0.025 wall strain per step, the §4.3 runs' step), and
   ``krylov`` also without its per-cell mobility cache (ib.krylov_cache false) and at 6.25 us.  Each
   scheme keeps its fastest block of steps, the blocks alternating between the schemes; the
   figure that matters is the wall time per simulated microsecond, and its ratio to explicit's.
2. ``cells``: the same cells at 10 um spacing in channels of proportional length (1, 2, 4, 8, 16,
   32 cells: 10 ... 320 um), ``implicit`` (up to 8) and ``krylov`` at 3.125 us, each in its own
   process: seconds per step and per unit wall strain, GMRES iterations, peak memory.

3. ``grid`` (``--grid-study``): the eight-cell scene with ``krylov`` at 32, 48 and 64 points per
   10 um, each in its own process: seconds per step and the process's peak memory.
4. ``dt`` (``--dt-study``): speed against accuracy of ``krylov`` in the eight-cell scene: 2 ms
   at dt = 1.5625 ... 12.5 us, each cell's centroid at the end against the finest run's.

    python benchmarks/scaling.py | tee benchmarks/results/scaling.jsonl
"""

from __future__ import annotations

import argparse
import json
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


def _blocks(steppers: dict, sizes: dict, rounds: int) -> dict:
    """Fastest seconds per step of each stepper over ``rounds`` alternating blocks."""
    best = {k: float("inf") for k in steppers}
    for _ in range(rounds):
        for k, st in steppers.items():
            best[k] = min(best[k], st.block(sizes[k]))
    return best


#: the eight-cell scene's runs: name -> (scheme, dt in us or None for explicit's, ib options)
SCENE_RUNS = {
    "euler": ("euler", None, {}),
    "implicit": ("implicit", DT_LARGE_MS * 1e3, {}),
    "krylov": ("krylov", DT_LARGE_MS * 1e3, {}),
    "krylov_nocache": ("krylov", DT_LARGE_MS * 1e3, {"krylov_cache": False}),
    "krylov_6.25": ("krylov", 2 * DT_LARGE_MS * 1e3, {}),
}
SCENE_STEPS = {"euler": 50, "implicit": 3}  # steps per block (krylov: 5)


def scene_costs(rounds: int) -> list[dict]:
    """Seconds per step and per simulated us of each of SCENE_RUNS, and explicit's over it."""
    dt_explicit = 0.5 * explicit_dt_for_case(cfgmod.from_dict(scene(8, "euler", 1e-5))) * 1e-3
    dts, steppers = {}, {}
    for k, (scheme, dt_us, ib) in SCENE_RUNS.items():
        dts[k] = dt_explicit if dt_us is None else dt_us * 1e-3
        data = scene(8, scheme, dts[k])
        data["ib"].update(ib)
        steppers[k] = Stepper(data)
    best = _blocks(steppers, {k: SCENE_STEPS.get(k, 5) for k in steppers}, rounds)
    per_us = {k: best[k] / (dts[k] * 1e3) for k in steppers}
    out = []
    for k, st in steppers.items():
        scheme, _, ib = SCENE_RUNS[k]
        row = {"bench": "scene", "scheme": scheme, "cells": 8, "grid": "80x10/64",
               "dt_us": dts[k] * 1e3, "s_per_step": best[k], "s_per_us": per_us[k],
               "explicit_over_this_per_us": per_us["euler"] / per_us[k],
               "parts": st.timer.per_step(st.steps)}
        if scheme == "krylov":
            row["krylov_cache"] = ib.get("krylov_cache", True)
            row["gmres_iterations_per_step"] = st.coupling.total_iterations / st.steps
            row["solves_per_step"] = st.coupling.solves / st.steps
            row["gathers_per_step"] = sum(c.gathers for c in st.coupling.caches) / (st.steps + 5)
        out.append(row)
    return out


CELLS_CHILD = """
import json, resource, sys
sys.path.insert(0, {here!r})
from scaling import scene, Stepper
st = Stepper(scene({n}, {scheme!r}, {dt!r}))
t = min(st.block({steps}) for _ in range({rounds}))
row = {{"s_per_step": t, "markers": len(st.state.bodies.markers),
       "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
       "parts": st.timer.per_step(st.steps)}}
if {scheme!r} == "krylov":
    row["gmres_iterations_per_step"] = st.coupling.total_iterations / st.steps
print(json.dumps(row))
"""


def cell_costs(counts: tuple[int, ...], rounds: int) -> list[dict]:
    """Each (cells, scheme) in its own process: its fastest block and its own peak memory
    (``implicit`` up to 8 cells: its dense mobility grows with the square of the markers)."""
    import subprocess

    out = []
    for n in counts:
        for k in ("implicit", "krylov") if n <= 8 else ("krylov",):
            code = CELLS_CHILD.format(here=str(Path(__file__).resolve().parent), n=n,
                                      scheme=k, dt=DT_LARGE_MS,
                                      steps={"implicit": 2, "krylov": 3}[k], rounds=rounds)
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               check=True)
            row = json.loads(r.stdout.strip().splitlines()[-1])
            out.append({"bench": "cells", "scheme": k, "cells": n, "grid": f"{10 * n}x10/64",
                        "dt_us": DT_LARGE_MS * 1e3, **row,
                        "s_per_unit_strain": row["s_per_step"] / (DT_LARGE_MS * 1e3
                                                                  * WALL_STRAIN_RATE),
                        "memory": "own process"})
    return out


def dt_study(dts_us=(1.5625, 3.125, 6.25, 12.5), end_ms: float = 2.0) -> list[dict]:
    import io
    import tempfile
    import time

    import numpy as np

    from fem_rbc.io.checkpoint import load_checkpoint
    from fem_rbc.run import run_case

    runs = {}
    for dt in dts_us:
        data = scene(8, "krylov", dt * 1e-3)
        data["time"] = {"dt_ms": dt * 1e-3, "end_time_ms": end_ms, "output_every": 100}
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_case(cfgmod.from_dict(data), Path(tmp) / "r", "overwrite",
                           stream=io.StringIO())
            wall = time.perf_counter() - t0
            X = load_checkpoint(Path(tmp) / "r" / "checkpoint.npz")["X"]
        runs[dt] = (res, wall, X.mean(axis=1) if res.status == "finished" else None)
    ref = runs[min(dts_us)][2]
    out = []
    for dt, (res, wall, c) in runs.items():
        out.append({"bench": "dt", "scheme": "krylov", "krylov_cache": True, "cells": 8,
                    "grid": "80x10/64", "dt_us": dt, "end_ms": end_ms, "status": res.status,
                    "wall_s": wall, "steps": res.summary.get("steps"),
                    "max_centroid_dev_um": None if c is None else float(np.abs(c - ref).max())})
    return out


GRID_CHILD = """
import json, resource, sys
sys.path.insert(0, {here!r})
from scaling import scene, Stepper
st = Stepper(scene(8, "krylov", {dt!r}, ppu={ppu}))
t = min(st.block(3) for _ in range(3))
print(json.dumps({{"s_per_step": t, "maxrss_mb": resource.getrusage(
    resource.RUSAGE_SELF).ru_maxrss / 1024, "markers": len(st.state.bodies.markers),
    "gmres_iterations_per_step": st.coupling.iterations}}))
"""


def grid_study(ppus=(32, 48, 64)) -> list[dict]:
    import subprocess

    out = []
    for ppu in ppus:
        code = GRID_CHILD.format(here=str(Path(__file__).resolve().parent), dt=DT_LARGE_MS,
                                 ppu=ppu)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True)
        row = json.loads(r.stdout.strip().splitlines()[-1])
        out.append({"bench": "grid", "scheme": "krylov", "cells": 8,
                    "grid": f"80x10/{ppu}", "points_per_10um": ppu,
                    "dt_us": DT_LARGE_MS * 1e3, **row})
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cells", type=int, nargs="*", default=[1, 2, 4, 8, 16, 32])
    ap.add_argument("--skip-scene", action="store_true")
    ap.add_argument("--dt-study", action="store_true", help="only the dt study (4.)")
    ap.add_argument("--grid-study", action="store_true", help="only the grid study (3.)")
    args = ap.parse_args()
    m = meta()
    if args.grid_study:
        for row in grid_study():
            print(json.dumps({**m, **row}), flush=True)
        return
    if args.dt_study:
        for row in dt_study():
            print(json.dumps({**m, **row}), flush=True)
        return
    rows = [] if args.skip_scene else scene_costs(args.rounds)
    for row in rows:
        print(json.dumps({**m, **row}), flush=True)
    for row in cell_costs(tuple(args.cells), args.rounds):
        print(json.dumps({**m, **row}), flush=True)


if __name__ == "__main__":
    main()
