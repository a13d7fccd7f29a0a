"""The advection sub-step (2.30) of the Lie splitting by the wave-like equation method (§2.6.1).

With U = u^{n+1/6} frozen and divergence-free, each velocity component solves the transport
problem (2.41), equivalently the wave-like problem (2.42)-(2.43)

    int phi_tt v + int (U.grad phi)(U.grad v) = 0,   phi(0) = phi0,   phi_t(0) = -U.grad phi0,

discretised by the centred scheme (2.44)-(2.46) with tau = dt/Q:

    phi^1 = phi^0 - tau M^-1 C phi^0 - tau^2/2 M^-1 A phi^0        ((2.45) with (2.46) at q = 0)
    phi^{q+1} = 2 phi^q - phi^{q-1} - tau^2 M^-1 A phi^q,   q = 1 .. Q-1   (2.46)

A(phi)(v) = int (U.grad phi).(U.grad v), C(phi)(v) = int (U.grad phi).v (UFL forms, assembled as
vectors for the current phi).  M is the diagonal (trapezoidal) mass: the forms are evaluated on
the P1 space of the fine lattice triangulation T_h, whose trapezoidal (lumped) mass is h^2 per
free node, so the scheme is explicit.  Both elements' velocity nodes are that lattice (P1-iso-P2
is this space; Taylor-Hood's P2 nodes on T_2h are the same nodes, and the reduced unknowns of
fem_rbc.flow.constraints are ordered by lattice node for both), so a Taylor-Hood velocity is
advected as its P1 interpolant on T_h: P2's own vertex weights vanish under the trapezoidal rule,
and a consistent P2 mass would make the scheme implicit.  It is stable while
tau <= c h/||U||_inf (§2.6.1): Q is chosen each step from the current velocity,
Q = ceil(dt ||U||_inf / (c h)).  The wall rows keep their
Dirichlet values (W_0h: U.n = 0 there, no inflow boundary).
"""

from __future__ import annotations

import math

import dolfinx.fem
import numpy as np
import ufl
from mpi4py import MPI

from fem_rbc.flow.constraints import Reduction
from fem_rbc.flow.fields import assemble_load, to_function
from fem_rbc.flow.spaces import FlowSpaces


class WaveAdvection:
    """Explicit wave-like advection of a velocity field by a frozen velocity field.

    ``spaces``/``red``: the fine-lattice P1 space (P1-iso-P2's velocity space) and its
    reduction, in which the forms live; ``red_in``: the reduction of the flow model's velocity
    (the same one for P1-iso-P2, Taylor-Hood's otherwise)."""

    def __init__(self, spaces: FlowSpaces, red: Reduction, red_in: Reduction, cfl: float,
                 comm: MPI.Comm = MPI.COMM_WORLD):
        V = spaces.V
        self.spaces, self.red, self.red_in, self.cfl, self.comm = spaces, red, red_in, cfl, comm
        self.U = dolfinx.fem.Function(V)
        self.phi = dolfinx.fem.Function(V)
        v = ufl.TestFunction(V)
        adv = ufl.dot(ufl.grad(self.phi), self.U)  # (U . grad) phi, componentwise
        self.a_form = dolfinx.fem.form(ufl.inner(adv, ufl.dot(ufl.grad(v), self.U)) * ufl.dx)
        self.c_form = dolfinx.fem.form(ufl.inner(adv, v) * ufl.dx)
        self.Kt = red.K_u.T.tocsr()
        self.Kt_in = red_in.K_u.T.tocsr()
        self.counts_in = np.asarray(self.Kt_in @ np.ones(red_in.K_u.shape[0]))
        x = spaces.u_nodes[:, 0]
        seam = np.isclose(x, 0.0) | np.isclose(x, spaces.grid.length)
        w = np.repeat(np.where(seam, 0.5, 1.0) * spaces.grid.h ** 2, 2)  # lattice trapezoid
        self.m_inv = 1.0 / (self.Kt @ w)  # = 1/h^2 on every free dof
        self.last_q = 0

    def substeps(self, U: np.ndarray, dt: float) -> int:
        """Q with tau = dt/Q <= cfl h / ||U||_inf (§2.6.1)."""
        speed = float(np.hypot(U[0::2], U[1::2]).max()) if U.size else 0.0
        return max(1, math.ceil(dt * speed / (self.cfl * self.spaces.grid.h)))

    def _apply(self, form, full: np.ndarray) -> np.ndarray:
        """The reduced vector of a linear form at phi = full."""
        to_function(full, self.spaces.V, self.phi)
        return self.Kt @ assemble_load(form, self.spaces.V, self.comm)

    def _full(self, phi_r: np.ndarray) -> np.ndarray:
        return self.red.K_u @ phi_r + self.red.g

    def _reduced(self, u_in: np.ndarray) -> np.ndarray:
        """Free unknowns (ordered by lattice node) of a full vector of the model's space."""
        return (self.Kt_in @ (u_in - self.red_in.g)) / self.counts_in

    def advect(self, u: np.ndarray, dt: float, U: np.ndarray | None = None) -> np.ndarray:
        """phi(t + dt) of (2.30)/(2.41) from phi(t) = u, transported by U (default: U = u, the
        projected velocity u^{n+1/6} of the splitting).  Full vectors of the model's velocity
        space in and out."""
        prev = self._reduced(u)
        phi0 = self._full(prev)
        U_adv = phi0 if U is None else self._full(self._reduced(U))
        to_function(U_adv, self.spaces.V, self.U)
        q_max = self.substeps(U_adv, dt)
        tau = dt / q_max
        m = self.m_inv
        cur = prev - tau * m * self._apply(self.c_form, phi0) \
            - 0.5 * tau * tau * m * self._apply(self.a_form, phi0)
        for _ in range(1, q_max):
            nxt = 2.0 * cur - prev - tau * tau * m * self._apply(self.a_form, self._full(cur))
            prev, cur = cur, nxt
        self.last_q = q_max
        return self.red_in.K_u @ cur + self.red_in.g
