"""The many-cells chart from benchmarks/results/scaling.jsonl (benchmarks/scaling.py): seconds
per step against the number of cells for the dense ``implicit`` coupling and ``krylov``, with
linear and quadratic guides, and each scheme's wall time per simulated microsecond in the
eight-cell scene against explicit Euler's.

    python postprocess/scaling_chart.py [--results FILE] [--out docs/scaling.png]

Re-plots without re-running; writes the PNG and a CSV of the plotted figures next to it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from study_runs import write_csv  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
STYLE = {"implicit": ("s-", "implicit (dense mobility)"), "krylov": ("o-", "krylov"),
         "euler": ("^-", "explicit Euler, half its limit")}


def read(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def plot(rows: list[dict], out: Path) -> None:
    cells = [r for r in rows if r["bench"] == "cells"]
    scene = [r for r in rows if r["bench"] == "scene"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [3, 2]})
    for scheme in ("implicit", "krylov"):
        rs = sorted((r for r in cells if r["scheme"] == scheme), key=lambda r: r["cells"])
        if rs:
            mk, label = STYLE[scheme]
            ax.loglog([r["cells"] for r in rs], [r["s_per_step"] for r in rs], mk, label=label)
    ref = next((r for r in cells if r["scheme"] == "krylov" and r["cells"] == 4), None)
    if ref:
        n = [1, 16]
        ax.loglog(n, [ref["s_per_step"] * k / 4 for k in n], "k:", lw=1, label="∝ cells")
        ax.loglog(n, [ref["s_per_step"] * (k / 4) ** 2 for k in n], "k--", lw=1,
                  label="∝ cells²")
    ax.set(xlabel="cells (10 µm apart, channel 10 µm × cells)", ylabel="seconds per step",
           title="3.125 µs steps, 64 points per 10 µm")
    ax.set_xticks([1, 2, 4, 8, 16], ["1", "2", "4", "8", "16"])
    ax.legend(fontsize=8)
    names = [STYLE[r["scheme"]][1].split(" (")[0].split(",")[0] for r in scene]
    bx.bar(names, [r["s_per_us"] for r in scene], color=["0.6", "C0", "C1"][:len(scene)])
    bx.set_yscale("log")
    for k, r in enumerate(scene):
        bx.text(k, r["s_per_us"], f"{r['s_per_us']:.3g} s\n(dt {r['dt_us']:.3g} µs)",
                ha="center", va="bottom", fontsize=8)
    bx.set(ylabel="wall seconds per simulated µs", title="§4.3 scene, 8 cells, 80 × 10 µm")
    bx.set_ylim(top=max(r["s_per_us"] for r in scene) * 4)
    fig.tight_layout()
    fig.savefig(out, dpi=130)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks/results/scaling.jsonl")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "scaling.png")
    args = ap.parse_args(argv)
    rows = read(args.results)
    plot(rows, args.out)
    write_csv(args.out.with_suffix(".csv"),
              [{k: r.get(k) for k in ("bench", "scheme", "cells", "markers", "dt_us",
                                      "s_per_step", "s_per_us", "gmres_iterations_per_step")}
               for r in rows])
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
