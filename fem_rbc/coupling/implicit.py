"""The linearly implicit (Rosenbrock-Euler) IB coupling for stationary Stokes flow.

With the mobility of the Green's table (fem_rbc.coupling.greens), U(X) = J u_bg + M(X) F(X),
and the membrane forces linearised about X^n (K = dF/dX, eq. 2.12 differentiated):

    (I - dt M(X^n) K(X^n)) (X^{n+1} - X^n) = dt (J(X^n) u_bg + M(X^n) F(X^n)).

This removes the stiff stretch/area time-step limit of the explicit scheme (eq. 2.25) and needs
no FE solve per step; the fluid field is recomputed only when it is written (``refresh``).  It
requires a stationary, linear, constant-viscosity flow: the table is A^-1 of one operator.
"""

from __future__ import annotations

import numpy as np

from fem_rbc.bodies import BodySet
from fem_rbc.coupling.base import BodyForcing, Requirements
from fem_rbc.coupling.greens import GreensTable
from fem_rbc.coupling.transfer import Transfer
from fem_rbc.flow.model import FlowModel, FlowState
from fem_rbc.timing import Timer


def block_product(M: np.ndarray, blocks: list[np.ndarray]) -> np.ndarray:
    """M K for K block-diagonal (one block per cell, in marker order)."""
    MK = np.empty_like(M)
    a = 0
    for blk in blocks:
        b = a + len(blk)
        MK[:, a:b] = M[:, a:b] @ blk
        a = b
    return MK


class GreensImplicit:
    """Linearly implicit coupling on the lattice Green's table (stationary Stokes only)."""

    name = "implicit"
    requires = Requirements(stationary=True, linear=True, constant_viscosity=True)

    def __init__(self, flow: FlowModel, transfer: Transfer, timer: Timer):
        self.flow, self.transfer, self.timer = flow, transfer, timer
        with timer("greens_table_setup"):
            self.greens = GreensTable(flow)

    def initial_flow(self, bodies: BodySet) -> FlowState:
        return self.flow.initial_state(BodyForcing(self.transfer, bodies, self.timer))

    def step(self, state: FlowState, bodies: BodySet) -> tuple[FlowState, BodySet]:
        dt = self.flow.dt
        moved = bodies.moved(self.velocity(bodies), dt)
        return FlowState(state.t + dt, state.step + 1, state.u, state.p), moved

    def velocity(self, bodies: BodySet) -> np.ndarray:
        """The mean velocity (X^{n+1} - X^n)/dt of the linearly implicit step, (M, 2)."""
        X, tm = bodies.markers, self.timer
        U_bg = self.transfer.interpolate(X, self.greens.u_bg).ravel()
        with tm("mobility"):
            M = self.greens.mobility(self.transfer.weights(X))
        with tm("membrane"):
            F = bodies.forces().ravel()
            blocks = bodies.force_blocks()
        with tm("implicit_solve"):
            A = np.eye(len(M)) - self.flow.dt * block_product(M, blocks)
            U = np.linalg.solve(A, U_bg + M @ F)
        return U.reshape(-1, 2)

    def refresh(self, state: FlowState, bodies: BodySet) -> FlowState:
        """The fluid field of the current bodies (for output): one solve."""
        load = BodyForcing(self.transfer, bodies, self.timer).load(state)
        with self.timer("solve"):
            u, p = self.flow.solve(load, None)
        return FlowState(state.t, state.step, u, p)
