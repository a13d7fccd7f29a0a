"""Speed against accuracy for the shear cell of the default demo (s* = 0.7, 500/s, Ca = 0.455,
R0/w = 0.4, 28 x 14 um periodic channel): steady inclination angle, its error against a
reference run, and the wall time to reach the steady angle within 0.5 deg, over the time step,
the grid, the membrane resolution N, the transfer kernel and explicit vs implicit coupling.

    python benchmarks/speed_accuracy.py --out results/speed_accuracy \
        > benchmarks/results/speed_accuracy.jsonl
    python benchmarks/speed_accuracy.py --out results/speed_accuracy --plot-only

One JSON line per run; the chart (error against wall time) is speed_accuracy.png in --out and
is copied to docs/.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from fem_rbc import config
from fem_rbc.analysis.steady import steady_time
from fem_rbc.run import run_case

BASE = {
    "name": "speed_accuracy",
    "channel": {"length_um": 28.0, "height_um": 14.0, "points_per_10um": 40},
    "flow": {"model": "stokes", "drive": "shear", "shear_rate_per_s": 500.0},
    "ib": {"scheme": "implicit", "kernel": "peskin4"},
    "time": {"dt_ms": 2e-3, "end_time_ms": 20.0, "output_every": 50, "checkpoint_every": 10**6,
             "stop_when_steady": True, "steady_window_strain": 1.0, "steady_tol_deg": 0.05},
    "output": {"fields": False},
}
SHEAR = 5e-4  # 1/us

# (label, overrides)
RUNS = [
    ("reference ppu80 dt1", {"channel.points_per_10um": 80, "time.dt_ms": 1e-3}),
    ("implicit ppu40 dt2", {}),
    ("implicit ppu40 dt5", {"time.dt_ms": 5e-3, "time.output_every": 20}),
    ("implicit ppu40 dt10", {"time.dt_ms": 1e-2, "time.output_every": 10}),
    ("implicit ppu20 dt2", {"channel.points_per_10um": 20}),
    ("implicit ppu60 dt2", {"channel.points_per_10um": 60}),
    ("implicit ppu40 N38", {"cell.n_nodes": 38}),
    ("implicit ppu40 N152", {"cell.n_nodes": 152}),
    ("implicit ppu40 roma3", {"ib.kernel": "roma3"}),
    ("implicit ppu40 cosine4", {"ib.kernel": "cosine4"}),
    ("implicit ppu40 fe", {"ib.kernel": "fe"}),
    ("p1_iso_p2 ppu40 dt2", {"flow.element": "p1_iso_p2"}),
]


def case(over: dict) -> config.CaseConfig:
    data = json.loads(json.dumps(BASE))
    cell = {"s_star": 0.7, "center_um": [14.0, 7.0], "angle_deg": 20.0}
    for k, v in over.items():
        sec, key = k.split(".")
        if sec == "cell":
            cell[key] = v
        else:
            data.setdefault(sec, {})[key] = v
    data["cells"] = [cell]
    return config.from_dict(data)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="results/speed_accuracy")
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--only", nargs="*")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    store = out / "runs.jsonl"
    if not args.plot_only:
        for label, over in RUNS:
            if args.only and label not in args.only:
                continue
            t0 = time.perf_counter()
            res = run_case(case(over), out / label.replace(" ", "_"), mode="overwrite",
                           stream=open(os.devnull, "w"))
            wall = time.perf_counter() - t0
            d = np.genfromtxt(out / label.replace(" ", "_") / "cells.csv", delimiter=",",
                              names=True)
            s = res.summary
            final = s["steady_angle_deg"] if s["steady"] else float(d["theta_deg"][-1])
            t_st = steady_time(d["t"] * 1e3, d["theta_deg"], tol_deg=0.5, final_mean=final)
            frac = (t_st / (d["t"][-1] * 1e3)) if t_st is not None else None
            row = {"benchmark": "speed_accuracy", "label": label, "overrides": over,
                   "steady": s["steady"], "steady_angle_deg": final, "strain": s["strain"],
                   "steps": s["steps"], "wall_time_s": wall,
                   "time_per_step_s": s["time_per_step_s"],
                   "parts_s": s["time_per_step_parts_s"],
                   "strain_to_within_0.5deg": None if t_st is None else t_st * SHEAR,
                   "wall_to_within_0.5deg_s": None if frac is None else frac * wall,
                   "area_drift": s["area_drift"],
                   "machine": f"{platform.machine()} {os.cpu_count()} cpu",
                   "loadavg_1min": os.getloadavg()[0], "date": datetime.date.today().isoformat()}
            print(json.dumps(row), flush=True)
            with store.open("a") as fh:
                fh.write(json.dumps(row) + "\n")
    plot(store, out / "speed_accuracy.png")
    return 0


def plot(store: Path, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = {}
    for line in store.read_text().splitlines():
        r = json.loads(line)
        rows[r["label"]] = r  # last run of a label wins
    ref = next((r for k, r in rows.items() if k.startswith("reference")), None)
    if ref is None:
        return
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for k, r in rows.items():
        if r is ref:
            continue
        err = abs(r["steady_angle_deg"] - ref["steady_angle_deg"])
        ax.loglog(max(r["wall_to_within_0.5deg_s"] or r["wall_time_s"], 1e-2), max(err, 1e-3),
                  "o")
        ax.annotate(k, (max(r["wall_to_within_0.5deg_s"] or r["wall_time_s"], 1e-2),
                        max(err, 1e-3)), fontsize=7)
    ax.set(xlabel="wall time to the steady angle within 0.5 deg [s]",
           ylabel="|steady angle - reference| [deg]",
           title=f"reference {ref['steady_angle_deg']:.2f} deg (ppu 80, dt 1 us)")
    fig.tight_layout()
    fig.savefig(path, dpi=130)


if __name__ == "__main__":
    raise SystemExit(main())
