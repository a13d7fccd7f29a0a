"""`fem-rbc info`: what a case will do, before anything runs (no mesh is built)."""

from __future__ import annotations

from fem_rbc import config as cfgmod
from fem_rbc import scene
from fem_rbc.stability import explicit_dt_for_case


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
    if cfg.cells:
        est = explicit_dt_for_case(cfg)
        info["stability"] = {"scheme": cfg.ib.scheme, "explicit_max_dt_us": est,
                             "dt_us": ph.dt, "dt_over_explicit_limit": ph.dt / est,
                             "binding": cfg.ib.scheme != "implicit",
                             "steps_per_unit_strain": (1 / ph.shear_rate / ph.dt)
                             if ph.shear_rate else None}
        scene.build_cells(cfg)  # wall / overlap checks
    return info
