"""One time step of the IB/Stokes scheme of §2.5.3, as named sub-steps.

    1. interpolate  U^n = J(X^n) u^n                       (eq. 2.24)
    2. move         X^{n+1} = X^n + dt U^n                   (eq. 2.25)
    3. force        F^{n+1} = -d(E + Gamma_s)/dX             (eq. 2.12)
    4. spread       f_B = S(X^{n+1}) F^{n+1}                 (eq. 2.21)
    5. solve        Stokes with f = f_p + f_B                (eq. 2.40, alpha = 0 or 1)

The ``midpoint`` scheme (stationary Stokes only) is the second-order predictor-corrector
X* = X^n + dt/2 U(X^n), X^{n+1} = X^n + dt U(X*), which costs two solves per step.

The ``implicit`` scheme (stationary Stokes only) is linearly implicit (Rosenbrock-Euler) in the
membrane forces: with U(X) = J u_bg + M(X) F(X) (fem_rbc.ib.mobility),

    (I - dt M(X^n) K(X^n)) (X^{n+1} - X^n) = dt (J(X^n) u_bg + M(X^n) F(X^n)),  K = dF/dX,

which removes the stiff stretch/area time-step limit of the explicit scheme; it needs no FE
solve per step (the fluid field is recomputed only when it is written).

The stepper orders the sub-steps and times them; the physics lives in fem_rbc.membrane
(forces), fem_rbc.ib (kernels, S and J) and fem_rbc.flow (the solve).
"""

from __future__ import annotations

import time
from collections import defaultdict
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from fem_rbc.flow.stokes import StokesSolver
from fem_rbc.ib import lattice as ibl
from fem_rbc.membrane import model

SCHEMES = ("euler", "midpoint", "implicit")


@dataclass
class FlowState:
    """Fluid unknowns (full global vectors) at time t after `step` steps."""

    t: float
    step: int
    u: np.ndarray
    p: np.ndarray


@dataclass
class CellState:
    """Membrane node positions X (n_cells, N, 2), unwrapped in x, and their parameters."""

    X: np.ndarray
    params: model.SpringParams
    area0: np.ndarray = field(default=None)

    def __post_init__(self):
        if self.area0 is None:
            self.area0 = np.abs(model.signed_area(self.X))


class UnstableError(RuntimeError):
    """The numerics broke down; `cause` is a short human-readable reason."""

    def __init__(self, step: int, t: float, cause: str):
        super().__init__(f"step {step}, t = {t:.6g} us: {cause}")
        self.step, self.t, self.cause = step, t, cause


@dataclass(frozen=True)
class Guards:
    """Bounds checked after every step (fem_rbc.config.OutputConfig)."""

    max_strain: float = 0.5
    max_area_change: float = 0.05
    wall_gap: float = 0.0  # nodes must stay this far from the walls


class IBStepper:
    """Explicit immersed-boundary coupling of a membrane set with a Stokes operator."""

    def __init__(self, stokes: StokesSolver, dt: float, kernel: str = "peskin4",
                 scheme: str = "euler", guards: Guards = Guards()):
        if scheme not in SCHEMES:
            raise ValueError(f"ib.scheme must be one of {SCHEMES}, got {scheme!r}")
        if scheme in ("midpoint", "implicit") and stokes.params.alpha != 0:
            raise ValueError(f"ib.scheme: {scheme} needs flow.model = stokes (stationary)")
        g = stokes.spaces.grid
        self.stokes, self.dt, self.kernel = stokes, dt, kernel
        self.scheme, self.guards = scheme, guards
        self.lattice = ibl.Lattice(g.h, g.nx, g.ny)
        if kernel == "fe":  # the FE variant: basis functions at X (exactly u_h(X))
            from fem_rbc.ib.fe_transfer import fe_weights

            sp_ = stokes.spaces
            self._build_weights = lambda X: fe_weights(self.lattice, X, sp_.element,
                                                       sp_.diagonal)
        else:
            self._build_weights = lambda X: ibl.weights(self.lattice, X, kernel)
        self._last_weights: tuple[np.ndarray, object] | None = None
        self.timings: dict[str, float] = defaultdict(float)
        if scheme == "implicit":
            from fem_rbc.ib.mobility import GreensTable

            t0 = time.perf_counter()
            self.greens = GreensTable(stokes)
            self.timings["greens_table_setup"] = time.perf_counter() - t0

    def _weights(self, X: np.ndarray):
        """W(X) of eqs. 2.21/2.24.  A step spreads at X^{n+1} and the next step interpolates at
        the same X^{n+1}: the last matrix is reused when it is asked for the same (unmodified,
        positions are never changed in place) array again."""
        if self._last_weights is not None and self._last_weights[0] is X:
            return self._last_weights[1]
        W = self._build_weights(X.reshape(-1, 2))
        self._last_weights = (X, W)
        return W

    @contextmanager
    def _timed(self, name: str):
        t0 = time.perf_counter()
        yield
        self.timings[name] += time.perf_counter() - t0

    # --- the named sub-steps ---------------------------------------------------------------
    def interpolate(self, X: np.ndarray, u: np.ndarray) -> np.ndarray:
        """U(X) = sum_j h^2 u(x_j) D_h(X - x_j)  (eq. 2.24)."""
        with self._timed("interpolate"):
            W = self._weights(X)
            return ibl.interpolate(W, self.stokes.lattice_velocity(u)).reshape(X.shape)

    def move(self, X: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        """X + dt U  (eq. 2.25)."""
        return X + dt * U

    def force(self, X: np.ndarray, params: model.SpringParams) -> np.ndarray:
        """Membrane forces (eq. 2.12)."""
        with self._timed("membrane"):
            return model.membrane_forces(X, params)

    def spread(self, X: np.ndarray, F: np.ndarray) -> np.ndarray:
        """FE load of f_B = sum F_k D_h(X_k - x)  (eq. 2.21), lumped: b_j = h^2 f_B(x_j)."""
        with self._timed("spread"):
            W = self._weights(X)
            return self.stokes.lattice_load(ibl.spread_load(W, F.reshape(-1, 2)))

    def solve(self, load: np.ndarray | None, u_prev: np.ndarray | None):
        with self._timed("solve"):
            return self.stokes.solve(load, u_prev)

    # --- orderings -------------------------------------------------------------------------
    def initial_flow(self, cells: CellState | None, u0: np.ndarray | None = None) -> FlowState:
        """u^0: the flow of the initial forces (stationary), or the given/zero field."""
        load = None if cells is None else self.spread(cells.X, self.force(cells.X, cells.params))
        if self.stokes.params.alpha == 0:
            u, p = self.solve(load, None)
        else:
            u = np.zeros(self.stokes.spaces.n_u) if u0 is None else u0
            p = np.zeros(self.stokes.spaces.n_p)
        return FlowState(0.0, 0, u, p)

    def velocity_of(self, X: np.ndarray, params, u_prev) -> tuple[np.ndarray, np.ndarray]:
        """Flow driven by the membrane at X: force, spread, solve."""
        return self.solve(self.spread(X, self.force(X, params)), u_prev)

    def step(self, flow: FlowState, cells: CellState) -> tuple[FlowState, CellState]:
        dt = self.dt
        if self.scheme == "implicit":
            X = self.move(cells.X, self.implicit_velocity(cells), dt)
            new_cells = CellState(X, cells.params, cells.area0)
            new_flow = FlowState(flow.t + dt, flow.step + 1, flow.u, flow.p)
            self.check(new_flow, new_cells)
            return new_flow, new_cells
        U = self.interpolate(cells.X, flow.u)
        if self.scheme == "midpoint":
            X_half = self.move(cells.X, U, dt / 2)
            u_half, _ = self.velocity_of(X_half, cells.params, flow.u)
            U = self.interpolate(X_half, u_half)
        X = self.move(cells.X, U, dt)
        u, p = self.velocity_of(X, cells.params, flow.u)
        new_flow = FlowState(flow.t + dt, flow.step + 1, u, p)
        new_cells = CellState(X, cells.params, cells.area0)
        self.check(new_flow, new_cells)
        return new_flow, new_cells

    def implicit_velocity(self, cells: CellState) -> np.ndarray:
        """The mean velocity (X^{n+1} - X^n)/dt of the linearly implicit scheme."""
        X = cells.X
        with self._timed("interpolate"):
            W = self._weights(X)
            u_bg = self.stokes.lattice_velocity(self.greens.u_bg)
            U_bg = ibl.interpolate(W, u_bg).ravel()
        with self._timed("mobility"):
            M = self.greens.mobility(W)
        F = self.force(X, cells.params).ravel()
        with self._timed("membrane"):
            Kc = model.force_jacobian(X, cells.params)
        with self._timed("implicit_solve"):
            k = Kc.shape[1]
            MK = np.empty_like(M)
            for c in range(len(Kc)):  # M K with K block diagonal
                MK[:, c * k:(c + 1) * k] = M[:, c * k:(c + 1) * k] @ Kc[c]
            A = np.eye(len(M)) - self.dt * MK
            U = np.linalg.solve(A, U_bg + M @ F)
        return U.reshape(X.shape)

    def refresh(self, flow: FlowState, cells: CellState | None) -> FlowState:
        """The fluid field of the current membrane state, for output (implicit scheme only:
        the other schemes carry it already)."""
        if self.scheme != "implicit" or cells is None:
            return flow
        u, p = self.velocity_of(cells.X, cells.params, None)
        return FlowState(flow.t, flow.step, u, p)

    def step_flow_only(self, flow: FlowState) -> FlowState:
        u, p = self.solve(None, flow.u)
        return FlowState(flow.t + self.dt, flow.step + 1, u, p)

    # --- guards ----------------------------------------------------------------------------
    def check(self, flow: FlowState, cells: CellState) -> None:
        """Raise UnstableError on NaN/inf, over-stretched springs, area loss, wall contact."""
        g, step, t = self.guards, flow.step, flow.t
        if not (np.isfinite(cells.X).all() and np.isfinite(flow.u).all()):
            raise UnstableError(step, t, "NaN/inf in the membrane positions or the velocity")
        strain = np.max(model.stretch_strain(cells.X, cells.params.l0))
        if strain > g.max_strain:
            raise UnstableError(step, t, f"spring strain {strain:.3g} exceeds "
                                f"output.max_strain = {g.max_strain}")
        area = np.abs(model.signed_area(cells.X))
        change = np.max(np.abs(area / cells.area0 - 1))
        if change > g.max_area_change:
            raise UnstableError(step, t, f"cell area changed by {100 * change:.3g} % (bound "
                                f"output.max_area_change = {g.max_area_change})")
        y = cells.X[..., 1]
        H = self.stokes.spaces.grid.height
        if y.min() < g.wall_gap or y.max() > H - g.wall_gap:
            raise UnstableError(step, t, "a membrane node reached a wall")
