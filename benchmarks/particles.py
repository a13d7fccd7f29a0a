"""Cost of rigid particles (DLM constraint 2.35-2.36 in the linearly implicit coupling).

1. ``compound``: a compound cell (Phi = 0.2) against the same cell without inclusion, time per
   step in one run of this script (the issue's target: <= 1.3x), on the demo grid (28 x 14 um,
   40 points per 10 um, stationary Stokes) and with non-stationary Stokes; the two are stepped
   in alternating blocks and each keeps its fastest block (robust on a shared machine).
2. ``parts``: the step's parts (mobility, constrained solve, flow solves) for each.
3. ``count``: time per step against the number of free circles (particles only, 56 x 14 um).

    python benchmarks/particles.py >> benchmarks/results/particles.jsonl
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import time

from mpi4py import MPI

from fem_rbc import config as cfgmod
from fem_rbc import scene
from fem_rbc.run import build
from fem_rbc.simulation import SimState
from fem_rbc.timing import Timer

BASE = {
    "channel": {"length_um": 28.0, "height_um": 14.0, "points_per_10um": 40},
    "flow": {"model": "stokes", "drive": "shear", "shear_rate_per_s": 500.0},
    "ib": {"scheme": "implicit"},
    "time": {"dt_ms": 5e-3, "end_time_ms": 10.0},
}


def meta() -> dict:
    return {"machine": f"{platform.machine()} {os.cpu_count()} cpu",
            "date": datetime.date.today().isoformat(), "loadavg_1min": os.getloadavg()[0]}


class Stepper:
    """One case built as fem_rbc.run builds it, stepped in blocks."""

    def __init__(self, data: dict, warm: int = 5, comm: MPI.Comm = MPI.COMM_SELF):
        """``warm``: steps taken (untimed, uncounted) before the first block; ``comm``: the
        ranks the case runs on."""
        cfg = cfgmod.from_dict(data)
        ph = scene.physics(cfg)
        cells = scene.build_cells(cfg)
        self.timer = Timer()
        b = build(cfg, ph, cells, comm, self.timer, scene.build_particles(cfg, cells))
        self.coupling = b.coupling
        self.state = SimState(b.coupling.initial_flow(b.bodies), b.bodies)
        self.steps = 0
        if warm:
            self.block(warm)
        self.timer.totals.clear()
        self.steps = 0

    def block(self, n: int) -> float:
        """Seconds per step over n steps."""
        t0 = time.perf_counter()
        for _ in range(n):
            self.state = SimState(*self.coupling.step(self.state.flow, self.state.bodies))
        self.steps += n
        return (time.perf_counter() - t0) / n


def interleaved(datas: list[dict], n: int, rounds: int = 5) -> list[tuple[float, dict]]:
    """Per case: the fastest of ``rounds`` blocks of n / rounds steps, the blocks of the cases
    alternating (so that a change of load on a shared machine hits all cases alike), and the
    parts per step."""
    steppers = [Stepper(d) for d in datas]
    best = [float("inf")] * len(steppers)
    for _ in range(rounds):
        for k, st in enumerate(steppers):
            best[k] = min(best[k], st.block(max(1, n // rounds)))
    return [(b, st.timer.per_step(st.steps)) for b, st in zip(best, steppers)]


def compound(model: str, n: int) -> dict:
    cell = {"s_star": 0.7, "center_um": [14.0, 7.0], "angle_deg": 30.0}
    base = dict(BASE, flow=dict(BASE["flow"], model=model))
    (t_plain, parts_plain), (t_comp, parts_comp) = interleaved(
        [dict(base, cells=[cell]), dict(base, cells=[dict(cell, inclusion_fraction=0.2)])], n)
    return {"bench": "compound", "model": model, "grid": "28x14/40", "steps": n,
            "plain_s_per_step": t_plain, "compound_s_per_step": t_comp,
            "ratio": t_comp / t_plain, "parts_plain": parts_plain, "parts_compound": parts_comp}


def count(k: int, n: int) -> dict:
    L = 56.0
    parts = [{"shape": "circle", "radius_um": 1.0,
              "center_um": [L * (q + 0.5) / k, 7.0 + (2.0 if q % 2 else -2.0)]} for q in range(k)]
    data = dict(BASE, channel=dict(BASE["channel"], length_um=L), particles=parts)
    (t, p), = interleaved([data], n)
    return {"bench": "count", "model": "stokes", "grid": "56x14/40", "particles": k, "steps": n,
            "s_per_step": t, "parts": p}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=200)
    args = ap.parse_args()
    m = meta()
    for model in ("stokes", "unsteady_stokes"):
        print(json.dumps({**m, **compound(model, args.steps)}), flush=True)
    for k in (1, 2, 4, 8):
        print(json.dumps({**m, **count(k, args.steps)}), flush=True)


if __name__ == "__main__":
    main()
