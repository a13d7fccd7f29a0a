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
    """The rows of the results file, the latest of each run (bench, scheme, cells, grid, dt,
    krylov cache; a krylov row without ``krylov_cache`` is from before the cache) only:
    re-runs are appended."""
    latest = {}
    for line in path.read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            if r.get("scheme") == "krylov":
                r.setdefault("krylov_cache", False)  # the rows from before the cache
            key = tuple(r.get(k) for k in ("bench", "scheme", "cells", "grid", "dt_us",
                                            "krylov_cache", "end_ms"))
            latest.pop(key, None)  # keep the order of the latest runs
            latest[key] = r
    return list(latest.values())


def scene_label(r: dict) -> str:
    """A bar's name: the scheme, and for krylov its cache and a step other than 3.125 us."""
    name = STYLE[r["scheme"]][1].split(" (")[0].split(",")[0]
    if r["scheme"] == "krylov" and r.get("krylov_cache") is False:
        name += "\nno cache"
    if r["scheme"] == "krylov" and abs(r["dt_us"] - 3.125) > 1e-9:
        name += f"\n{r['dt_us']:.3g} µs"
    return name


def plot(rows: list[dict], out: Path) -> None:
    cells = [r for r in rows if r["bench"] == "cells"]
    order = {"euler": 0, "implicit": 1, "krylov": 2}
    scene = sorted((r for r in rows if r["bench"] == "scene"),
                   key=lambda r: (order[r["scheme"]], r["dt_us"], bool(r.get("krylov_cache"))))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [3, 3]})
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
    colours = {"euler": "0.6", "implicit": "C0", "krylov": "C1"}
    bx.bar([scene_label(r) for r in scene], [r["s_per_us"] for r in scene],
           color=[colours[r["scheme"]] for r in scene])
    bx.set_yscale("log")
    bx.tick_params(axis="x", labelsize=8)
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
