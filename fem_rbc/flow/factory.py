"""flow.model -> a FlowModel, from a registry (fem_rbc.flow.model.MODEL_TRAITS lists the names)."""

from __future__ import annotations

from collections.abc import Callable

from mpi4py import MPI

from fem_rbc.flow.model import FlowModel
from fem_rbc.flow.spaces import make_spaces
from fem_rbc.flow.stokes import StokesModel, StokesParams, StokesSolver
from fem_rbc.timing import Timer


def stokes_model(cfg, ph, grid, comm: MPI.Comm, timer: Timer) -> StokesModel:
    """Scheme 2.40: alpha = 0 (flow.model: stokes) or 1 (unsteady_stokes)."""
    spaces = make_spaces(grid, cfg.flow.element, comm)
    drive = {"mu": ph.mu, "u_bottom": ph.u_bottom, "u_top": ph.u_top,
             "body_force": (ph.f_x, 0.0)}
    solver = StokesSolver(spaces, StokesParams(rho=ph.rho, alpha=ph.alpha, dt=ph.dt,
                                               solver=cfg.flow.solver, **drive), comm)
    u0 = None
    if ph.alpha == 1 and cfg.flow.initial == "steady":  # start from the cell-free drive
        u0 = StokesSolver(spaces, StokesParams(**drive), comm).solve()[0]
    return StokesModel(solver, timer, u0)


FLOW_MODELS: dict[str, Callable[..., FlowModel]] = {
    "stokes": stokes_model,
    "unsteady_stokes": stokes_model,
}


def build_flow_model(cfg, ph, grid, comm: MPI.Comm, timer: Timer) -> FlowModel:
    return FLOW_MODELS[cfg.flow.model](cfg, ph, grid, comm, timer)
