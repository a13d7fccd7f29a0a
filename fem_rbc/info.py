"""`fem-rbc info`: what a case will do, before anything runs (no mesh is built)."""

from __future__ import annotations

from fem_rbc import config as cfgmod
from fem_rbc import scene
from fem_rbc.stability import explicit_dt_for_case

#: measured on the demo cell, implicit coupling, dt = 5 us, one run
#: (benchmarks/results/ns_vs_stokes.jsonl, 2026-12-15; incremental splitting): wall time to the
#: steady angle (62.3 s against 18.1 s) and the angle difference (23.103 against 23.136 deg)
NS_COST_RATIO, NS_ANGLE_DIFF_DEG, NEGLIGIBLE_RE = 3.4, 0.033, 0.1


def model_advice(cfg: cfgmod.CaseConfig, re: float) -> str | None:
    """One line for a Navier-Stokes case whose Re makes advection negligible."""
    if cfg.flow.model != "navier_stokes" or re >= NEGLIGIBLE_RE:
        return None
    return (f"Re = {re:.2g}: advection is negligible; flow.model: stokes with ib.scheme: "
            f"implicit reached the demo's steady angle {NS_COST_RATIO:g}x faster, "
            f"{NS_ANGLE_DIFF_DEG:g} deg from navier_stokes at dt = 5 us (unsteady_stokes: 0.002 "
            "deg; benchmarks/results/ns_vs_stokes.jsonl)")


def case_info(cfg: cfgmod.CaseConfig) -> dict:
    ph = scene.physics(cfg)
    scene.check_models(cfg)
    grid = scene.grid_of(cfg)
    nx, ny = grid.nx, grid.ny
    n_vel = 2 * nx * (ny - 1)  # free velocity unknowns on the lattice
    n_p = (nx // 2) * (ny // 2 + 1) - 1
    info = {
        "case": cfg.name,
        "resolved": cfgmod.to_dict(cfg),
        "code_units": {"rho": ph.rho, "mu": ph.mu, "dt_us": ph.dt, "f_x": ph.f_x,
                       "u_walls": [ph.u_bottom, ph.u_top], "shear_rate_per_us": ph.shear_rate},
        "groups": scene.dimensionless_groups(cfg, ph),
        "mesh": {"lattice": [nx, ny], "h_um": grid.h, "element": cfg.flow.element,
                 "reduced_unknowns": n_vel + n_p},
        "steps": ph.n_steps,
    }
    advice = model_advice(cfg, info["groups"]["Re"])
    if advice:
        info["advice"] = advice
    if cfg.cells:
        est = explicit_dt_for_case(cfg)
        info["stability"] = {"scheme": cfg.ib.scheme, "explicit_max_dt_us": est,
                             "dt_us": ph.dt, "dt_over_explicit_limit": ph.dt / est,
                             "binding": cfg.ib.scheme != "implicit",
                             "steps_per_unit_strain": (1 / ph.shear_rate / ph.dt)
                             if ph.shear_rate else None}
        scene.build_cells(cfg)  # wall / overlap checks
    return info
