"""A converged reference with an error bar for the steady shear angle of the demo cell
(s* 0.7, R0/w 0.4, 500/s, Ca 0.455; 28 x 14 um periodic channel, implicit coupling).

    python postprocess/converged_angle.py [--out results/converged_angle] [--jobs 2]
                                          [--plot-only]

Two refinement series, each of three runs with a constant refinement ratio r = 1.5:

* grid: 40, 60, 90 points per 10 um with the membrane refined along (N = 76, 114, 171: the
  marker spacing stays at l0/h = 0.93) and the continuum moduli fixed (k_b and k_l multiples of
  fem_rbc.units.continuum_multiples), dt = 5 us;
* time step: dt = 10/3, 5 and 7.5 us (r = 1.5) at 60 points per 10 um.

Each series gives the observed order p = ln(e32 / e21) / ln r and the Richardson value
theta* = theta_1 + (theta_1 - theta_2) / (r^p - 1), and its grid-convergence index
GCI = 1.25 |theta_1 - theta_2| / (r^p - 1) (Roache's safety factor 1.25 for three runs),
valid when the three runs converge monotonically (0 < e32/e21: reported, and no GCI
otherwise).  The reference is the grid series' theta* with the two GCIs added in quadrature as
its uncertainty (the time-step error at dt = 5 us is the dt series' GCI at its middle run).
The steady angle of each run: the mean over the last strain unit once the angle changes by
less than 0.02 deg per unit strain.  The runs go through fem_rbc's sweep engine (resumable).
Writes docs/converged_angle.csv (the runs and the two extrapolations) and
docs/converged_angle.png.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from study_runs import basic_parser, write_csv  # noqa: E402

from fem_rbc import units  # noqa: E402
from fem_rbc.io.run_folder import read_summary  # noqa: E402
from fem_rbc.sweep import Sweep, SweepCase, check_cases, run_sweep  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "demo_shear.yaml"
R = 1.5
GRIDS = ((40, 76), (60, 114), (90, 171))  # (points per 10 um, N): l0/h = 0.93
DT_US = (10.0 / 3.0, 5.0, 7.5)
DT_GRID = GRIDS[1]
SAFETY = 1.25


def case(ppu: int, n: int, dt_us: float) -> SweepCase:
    kbm, klm = units.continuum_multiples(n)
    cell = (f"cells=[{{s_star: 0.7, center_um: [14.0, 7.0], angle_deg: 30.0, n_nodes: {n}, "
            f"k_b_multiple: {kbm!r}, k_l_multiple: {klm!r}}}]")
    sets = (f"channel.points_per_10um={ppu}", cell, f"time.dt_ms={dt_us * 1e-3!r}",
            "time.end_time_ms=40.0", "time.steady_tol_deg=0.02", "output.fields=false",
            "time.output_every=20")
    return SweepCase(f"ppu{ppu}_N{n}_dt{dt_us:.4g}", sets, {"ppu": ppu, "N": n, "dt_us": dt_us})


def series() -> dict[str, list[SweepCase]]:
    return {"grid": [case(p, n, 5.0) for p, n in GRIDS],
            "dt": [case(*DT_GRID, dt) for dt in DT_US]}


def richardson(theta: list[float], r: float = R) -> dict:
    """theta from the finest (theta[0]) to the coarsest run: order, extrapolation, GCI."""
    e21, e32 = theta[1] - theta[0], theta[2] - theta[1]
    out = {"e21_deg": e21, "e32_deg": e32, "ratio": e32 / e21 if e21 else None}
    if not e21 or e32 / e21 <= 0:
        return {**out, "order": None, "extrapolated_deg": None, "gci_deg": None,
                "monotone": False}
    p = math.log(abs(e32 / e21)) / math.log(r)
    den = r ** p - 1
    return {**out, "order": p, "extrapolated_deg": theta[0] - e21 / den,
            "gci_deg": SAFETY * abs(e21) / den, "monotone": True}


def angle(summary: dict) -> float | None:
    return summary.get("steady_angle_deg") if summary.get("steady") else None


def plot(rows: list[dict], res: dict, path: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, name, x_of, xlabel in (
            (axes[0], "grid", lambda r: 10.0 / r["ppu"], "grid step h [um] (N with it)"),
            (axes[1], "dt", lambda r: r["dt_us"], "time step [us] (60 points per 10 um)")):
        rs = [r for r in rows if r["series"] == name and r["angle_deg"] is not None]
        ax.plot([x_of(r) for r in rs], [r["angle_deg"] for r in rs], "o-", label="fem_rbc")
        x = res[name]
        if x["extrapolated_deg"] is not None:
            ax.errorbar([0.0], [x["extrapolated_deg"]], yerr=[x["gci_deg"]], fmt="s", color="k",
                        capsize=4, label=f"Richardson, p = {x['order']:.2f}, ± GCI")
        ax.set(xlabel=xlabel, ylabel="steady angle [deg]", xlim=(-0.02 * max(
            x_of(r) for r in rs) - 1e-9, None))
        ax.legend(fontsize=8)
    ref = res["reference"]
    fig.suptitle(f"demo cell s* 0.7, 500/s: reference {ref['angle_deg']:.2f} ± "
                 f"{ref['uncertainty_deg']:.2f} deg" if ref["angle_deg"] is not None
                 else "demo cell: no monotone grid convergence", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def main(argv: list[str] | None = None) -> int:
    args = basic_parser(__doc__, "converged_angle").parse_args(argv)
    groups = series()
    if not args.plot_only:
        cases = [c for cs in groups.values() for c in cs]
        cases = list({c.name: c for c in cases}.values())  # ppu60 dt5 is in both series
        check_cases(CASE, cases)
        run_sweep(Sweep(CASE, args.out, tuple(cases[::-1])), args.jobs)  # the costliest first
    rows, res = [], {}
    for name, cs in groups.items():
        theta = []
        for c in cs:
            s = read_summary(args.out / c.name) or {}
            a = angle(s)
            theta.append(a)
            rows.append({"series": name, **c.params, "angle_deg": a, "steps": s.get("steps"),
                         "wall_time_s": s.get("wall_time_s"), "status": s.get("status")})
        fine_first = theta[::-1] if name == "grid" else theta  # finest run first
        res[name] = richardson(fine_first) if None not in theta else \
            {"extrapolated_deg": None, "gci_deg": None, "order": None}
    g, d = res["grid"], res["dt"]
    ok = g["extrapolated_deg"] is not None
    unc = math.hypot(g["gci_deg"], d["gci_deg"] or 0.0) if ok else None
    res["reference"] = {"angle_deg": g["extrapolated_deg"], "uncertainty_deg": unc}
    for name in ("grid", "dt"):
        rows.append({"series": f"{name} extrapolation", **{k: v for k, v in res[name].items()}})
    rows.append({"series": "reference", "angle_deg": res["reference"]["angle_deg"],
                 "uncertainty_deg": unc})
    args.docs.mkdir(parents=True, exist_ok=True)
    write_csv(args.docs / "converged_angle.csv", rows)
    plot(rows, res, args.docs / "converged_angle.png")
    print(f"grid: {g}\ndt: {d}\nreference: {res['reference']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
