"""Cost of the viscosity contrast (§2.7, fem_rbc.flow.viscosity) against lambda = 1.

1. ``step``: time per step of the demo-size shear cell (28 x 14 um, 40 points per 10 um,
   stationary Stokes) at lambda = 1, 2, 5: constant_lhs with the large-step coupling
   (ib.scheme implicit, dt = 5 us) and variable with explicit Euler (dt = 0.02 us, about half
   its step limit); the cases are stepped in alternating blocks, each keeps its fastest block.
2. ``steady``: the issue's target figure, wall time to the steady angle of cases/demo_shear.yaml
   at lambda = 5 (constant_lhs, the faster scheme: see 1) over the same at lambda = 1, both run
   in this process one after the other, at the demo's dt (5 us) and at 20 us (end time 40 ms:
   lambda = 5 needs about twice the strain to settle).

    python benchmarks/viscosity.py >> benchmarks/results/viscosity.jsonl
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from particles import BASE, interleaved, meta  # noqa: E402

from fem_rbc import config as cfgmod  # noqa: E402
from fem_rbc.run import run_case  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CELL = {"s_star": 0.7, "center_um": [14.0, 7.0], "angle_deg": 30.0}


def case(lam: float, scheme: str) -> dict:
    fluid = {"viscosity_ratio": lam, "viscosity_scheme": scheme}
    if scheme == "variable":
        return dict(BASE, fluid=fluid, cells=[CELL], ib={"scheme": "euler"},
                    time={"dt_ms": 2e-5, "end_time_ms": 1.0})
    return dict(BASE, fluid=fluid, cells=[CELL])


def step_costs(n: int) -> list[dict]:
    out = []
    for scheme, lams in (("constant_lhs", (1.0, 2.0, 5.0)), ("variable", (1.0, 5.0))):
        res = interleaved([case(lam, scheme) for lam in lams], n)
        base = res[0][0]
        for lam, (t, parts) in zip(lams, res):
            out.append({"bench": "step", "scheme": scheme, "lambda": lam,
                        "coupling": "euler" if scheme == "variable" else "implicit",
                        "grid": "28x14/40", "steps": n, "s_per_step": t,
                        "ratio_to_lambda1": t / base, "parts": parts})
    return out


def steady(lam: float, dt_ms: float = 5e-3) -> dict:
    cfg = cfgmod.load(ROOT / "cases" / "demo_shear.yaml",
                      [f"fluid.viscosity_ratio={lam}", "output.fields=false",
                       f"time.dt_ms={dt_ms}", "time.end_time_ms=40.0"])
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        r = run_case(cfg, Path(tmp) / "run", "overwrite", stream=io.StringIO())
        wall = time.perf_counter() - t0
    return {"lambda": lam, "dt_ms": dt_ms, "status": r.status, "wall_s": wall,
            "steps": r.summary.get("steps"),
            "steady_angle_deg": r.summary.get("steady_angle_deg")}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--skip-steady", action="store_true")
    args = ap.parse_args()
    m = meta()
    for row in step_costs(args.steps):
        print(json.dumps({**m, **row}), flush=True)
    if not args.skip_steady:
        for dt_ms in (5e-3, 2e-2):  # the demo's step, and 4x (0.01 strain per step)
            one, five = steady(1.0, dt_ms), steady(5.0, dt_ms)
            print(json.dumps({**m, "bench": "steady", "case": "demo_shear", "dt_ms": dt_ms,
                              "scheme": "constant_lhs", "lambda1": one, "lambda5": five,
                              "ratio": five["wall_s"] / one["wall_s"]}), flush=True)


if __name__ == "__main__":
    main()
