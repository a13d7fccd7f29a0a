"""Steady tank-treading angle against s* for two confinements (§3.1, Fig. 3.4), PNG + CSV.

    python postprocess/shear_sweep.py --out results/shear_sweep [--shear-rate 500] [--quick]

Each (s*, confinement) runs cases/shear_tanktreading.yaml with overrides (channel height
14 um -> R0/w = 0.4, 7 um -> 0.8; s*; --length, --ppu) until the angle is steady, then
the angles are drawn
against s* with the 2D Keller-Skalak ellipse of equal reduced area (fem_rbc.analysis.theory).
Results are re-plotted from the CSV without re-running (--plot-only).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
S_STARS = (0.481, 0.6, 0.7, 0.8, 0.9, 1.0)
HEIGHTS = {0.4: 14.0, 0.8: 7.0}


def run_one(out: Path, s: float, conf: float, extra: list[str], length: float = 112.0,
            ppu: int = 80) -> dict:
    H = HEIGHTS[conf]
    folder = out / f"s{s:g}_c{conf:g}"
    sets = [f"channel.height_um={H}", f"cells=[{{s_star: {s}, center_um: [{length / 2}, {H / 2}], "
            f"angle_deg: 30.0}}]", f"channel.length_um={length}",
            f"channel.points_per_10um={ppu}"] + extra
    cmd = [sys.executable, "-m", "fem_rbc", "run", str(ROOT / "cases/shear_tanktreading.yaml"),
           "--out", str(folder), "--overwrite"] + [a for x in sets for a in ("--set", x)]
    subprocess.run(cmd, check=False)
    summary = json.loads((folder / "summary.json").read_text())
    return {"s_star": s, "confinement": conf, "steady": summary.get("steady"),
            "angle_deg": summary.get("steady_angle_deg") or summary.get("final_angle_deg"),
            "strain": summary.get("strain"), "wall_time_s": summary.get("wall_time_s"),
            "Ca": summary["groups"]["Ca"], "area_drift": summary.get("area_drift")}


def plot(rows: list[dict], path: Path) -> None:
    from fem_rbc.analysis.theory import keller_skalak_angle_for_reduced_area

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for conf, mk in ((0.4, "o"), (0.8, "s")):
        r = sorted((x for x in rows if x["confinement"] == conf), key=lambda x: x["s_star"])
        ax.plot([x["s_star"] for x in r], [x["angle_deg"] for x in r], mk + "-",
                label=f"fem_rbc, R0/w = {conf}")
    ss = [0.45 + 0.005 * i for i in range(111)]
    ax.plot(ss, [keller_skalak_angle_for_reduced_area(min(s, 1.0)) for s in ss], "k--",
            lw=1, label="Keller-Skalak ellipse (unbounded)")
    ax.set(xlabel="swelling ratio s*", ylabel="steady inclination [deg]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="results/shear_sweep")
    ap.add_argument("--set", action="append", default=[], help="extra case overrides")
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--length", type=float, default=112.0, help="channel length [um]")
    ap.add_argument("--ppu", type=int, default=80, help="grid points per 10 um")
    ap.add_argument("--confinement", type=float, nargs="+", default=list(HEIGHTS))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = out / "steady_angles.csv"
    if not args.plot_only:
        rows = []
        for conf in args.confinement:
            for s in S_STARS:
                rows.append(run_one(out, s, conf, args.set, args.length, args.ppu))
                with table.open("w", newline="") as fh:
                    w = csv.DictWriter(fh, fieldnames=list(rows[0]))
                    w.writeheader()
                    w.writerows(rows)
    with table.open() as fh:
        rows = [{k: (float(v) if k not in ("steady",) and v not in ("", "None") else v)
                 for k, v in r.items()} for r in csv.DictReader(fh)]
    plot(rows, out / "steady_angles.png")
    print(out / "steady_angles.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
