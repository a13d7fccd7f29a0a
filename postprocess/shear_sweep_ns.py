"""§3.1 with Navier-Stokes: steady angle against s* under the Lie splitting (§2.5.2) next to the
stationary-Stokes sweep, both confinements (Fig. 3.4), PNG + CSV.

    python postprocess/shear_sweep.py --out results/shear_sweep_ns_c0.4 --length 28 --ppu 40 \
        --confinement 0.4 --set flow.model=navier_stokes --set flow.initial=steady \
        --set time.dt_ms=2.5e-3 --set time.output_every=200 --set output.fields=false
    (the same with 0.8), then
    python postprocess/shear_sweep_ns.py --stokes docs/shear_sweep_angles.csv --out docs \
        --ns results/shear_sweep_ns_c0.4 results/shear_sweep_ns_c0.8

Only reads the sweeps' CSV files (re-plottable without re-running).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path: Path) -> dict[tuple[float, float], float]:
    with path.open() as fh:
        return {(float(r["s_star"]), float(r["confinement"])): float(r["angle_deg"])
                for r in csv.DictReader(fh) if r["angle_deg"] not in ("", "None")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", nargs="+", type=Path, required=True, help="Navier-Stokes sweep dirs")
    ap.add_argument("--stokes", type=Path, default=Path("docs/shear_sweep_angles.csv"))
    ap.add_argument("--out", type=Path, default=Path("docs"))
    args = ap.parse_args(argv)
    ns: dict = {}
    for d in args.ns:
        ns.update(read(d / "steady_angles.csv"))
    stokes = read(args.stokes)
    keys = sorted(set(ns) & set(stokes), key=lambda k: (k[1], k[0]))
    rows = [{"s_star": s, "confinement": c, "stokes_deg": stokes[s, c],
             "navier_stokes_deg": ns[s, c], "difference_deg": ns[s, c] - stokes[s, c]}
            for s, c in keys]
    args.out.mkdir(parents=True, exist_ok=True)
    with (args.out / "shear_sweep_ns_vs_stokes.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for conf, mk in ((0.4, "o"), (0.8, "s")):
        r = [x for x in rows if x["confinement"] == conf]
        s = [x["s_star"] for x in r]
        ax.plot(s, [x["stokes_deg"] for x in r], mk + "-", label=f"Stokes, R0/w = {conf}")
        ax.plot(s, [x["navier_stokes_deg"] for x in r], mk + "--", mfc="none",
                label=f"Navier-Stokes, R0/w = {conf}")
    ax.set(xlabel="swelling ratio s*", ylabel="steady inclination [deg]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out / "shear_sweep_ns_vs_stokes.png", dpi=130)
    print(args.out / "shear_sweep_ns_vs_stokes.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
