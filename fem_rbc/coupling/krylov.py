"""The linearly implicit step, solved matrix-free (``ib.scheme: krylov``).

The step of fem_rbc.coupling.implicit,

    (I - dt M K) U = J u_bg + M F,      M = J R S,   X^{n+1} = X^n + dt U,

where R is the flow model's response to a load (stationary Stokes: A^-1; a non-stationary model:
the state-independent part of one step, flow.response), is solved by GMRES without forming M:
M f costs one spread (2.21), one flow response (one fast solve, fem_rbc.flow.fast) and one
interpolation (2.24), linear in the markers.  The dense all-pairs mobility of ``implicit`` costs
(2 M)^2 per step instead (2 s per step at 8 cells, 608 markers).

Preconditioner: the same step with each cell alone, (I - dt M_cc K_c)^-1, M_cc the cell's
self-mobility from the lattice Green's table (fem_rbc.coupling.greens): the stiff part of the
operator is each membrane's own elasticity and hydrodynamics; what couples cells decays like
exp(-pi |dx| / H) and is left to GMRES.  For one cell the blocks are the exact inverse (no
iteration); for two cells 10 um apart, 6 iterations per step to rtol 1e-8 at 5 us, against 104
without a preconditioner.  The blocks cost the sum over cells of (2 M_c)^2, linear in the number
of cells.  M_cc may be gathered only every ``refresh`` steps, but a stale self-mobility is a
poor inverse of the stiff modes (measured: one cell, 3-step-old blocks, 2.1 iterations per step
instead of none), so the default computes it every step.  With ``cache`` (the default) each cell
keeps its table block over a padded set of lattice nodes (fem_rbc.coupling.greens.MobilityCache)
and gathers it again only when its support leaves that set (8 cells at 3.125 us: about one step
in 20); the blocks are the same, bit for bit, at less than half the cost.  GMRES starts from the
blocks' solution (which keeps a resumed run identical to an uninterrupted one).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from fem_rbc.bodies import BodySet
from fem_rbc.coupling.greens import MobilityCache
from fem_rbc.coupling.implicit import GreensImplicit


def spans(sizes) -> list[slice]:
    """Consecutive slices of the given lengths (a cell's rows of a stacked vector)."""
    ends = np.cumsum([0, *sizes])
    return [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:])]


class KrylovImplicit(GreensImplicit):
    """The linearly implicit coupling by preconditioned GMRES on flow responses (module doc).

    ``rtol``: GMRES tolerance relative to the right-hand side; ``refresh``: steps between
    computations of the per-cell mobilities; ``cache``: keep each cell's table block between
    steps (MobilityCache).  ``iterations``: GMRES iterations of the last step."""

    name = "krylov"

    def __init__(self, flow, transfer, timer, rtol: float = 1e-8, refresh: int = 1,
                 window: int | None = None, cache: bool = True):
        """``window``: the Green's table's, which only the per-cell blocks use (one cell's
        span: the table is then small whatever the channel's length)."""
        super().__init__(flow, transfer, timer, window)
        self.rtol, self.refresh_every = rtol, refresh
        self.iterations = self.total_iterations = self.solves = 0
        self._M_cells: list[np.ndarray] | None = None
        self.cache = cache
        #: one MobilityCache per cell (with ``cache``), made with the first blocks
        self.caches: list[MobilityCache] = []
        self._cache_sizes: list[int] = []
        self._age = 0

    def _mobility(self, X: np.ndarray, f: np.ndarray) -> np.ndarray:
        """M f = J R S f for marker forces f (2 M,), interleaved."""
        self.solves += 1
        load = self.transfer.spread(X, f.reshape(-1, 2))
        with self.timer("solve"):
            u = self.flow.response(load)
        return self.transfer.interpolate(X, u).ravel()

    def _cell_blocks(self, X: np.ndarray, blocks: list[np.ndarray]) -> list[np.ndarray]:
        """Each cell's self-mobility M_cc, computed again every ``refresh`` steps (with
        ``cache``: from each cell's MobilityCache)."""
        sizes = [len(b) for b in blocks]
        if self._M_cells is None or self._age >= self.refresh_every or \
                sizes != [len(m) for m in self._M_cells]:
            if self.cache and sizes != self._cache_sizes:  # the cells changed: new caches
                self.caches, self._cache_sizes = [MobilityCache(self.greens) for _ in blocks], sizes
            mobility = [c.mobility for c in self.caches] if self.cache else \
                [self.greens.mobility] * len(blocks)
            W = self.transfer.weights(X).tocsc()
            with self.timer("mobility"):  # the cell's markers: half its interleaved rows
                self._M_cells = [mob(W[:, c]) for mob, c in
                                 zip(mobility, spans([n // 2 for n in sizes]))]
            self._age = 0
        self._age += 1
        return self._M_cells

    def _preconditioner(self, X, blocks, dt) -> spla.LinearOperator:
        """(I - dt M_cc K_c)^-1 per cell, the identity on markers without a block."""
        M_cells = self._cell_blocks(X, blocks)
        with self.timer("implicit_solve"):
            lus = [sla.lu_factor(np.eye(len(K)) - dt * M @ K) for M, K in zip(M_cells, blocks)]
        n, cells = 2 * len(X), spans([len(b) for b in blocks])

        def apply(r: np.ndarray) -> np.ndarray:
            out = np.array(r, dtype=float).ravel()
            for lu, c in zip(lus, cells):
                out[c] = sla.lu_solve(lu, out[c])
            return out

        return spla.LinearOperator((n, n), matvec=apply)

    def velocity(self, bodies: BodySet, u_bg: np.ndarray, carries_load: bool = False
                 ) -> tuple[np.ndarray, np.ndarray | None]:
        """The mean velocity of the linearly implicit step (M, 2), by GMRES (module doc);
        ``carries_load`` as in GreensImplicit.velocity (the right-hand side is then J u^n)."""
        if bodies.particle_rows() is not None:
            raise ValueError("ib.scheme krylov cannot carry rigid particles")
        X, dt = bodies.markers, self.flow.dt
        U_bg = self.transfer.interpolate(X, u_bg).ravel()
        with self.timer("membrane"):
            F = bodies.forces().ravel()
            blocks = bodies.force_blocks()
        rhs = U_bg if carries_load else U_bg + self._mobility(X, F)
        cells = spans([len(b) for b in blocks])

        def K(v: np.ndarray) -> np.ndarray:
            out = np.empty_like(v)
            for blk, c in zip(blocks, cells):
                out[c] = blk @ v[c]
            return out

        n = len(rhs)
        A = spla.LinearOperator((n, n), matvec=lambda v: v - dt * self._mobility(X, K(v.ravel())))
        P = self._preconditioner(X, blocks, dt)
        from fem_rbc import compat  # scipy's GMRES keywords (compat imports dolfinx: lazily)

        U, info, self.iterations = compat.gmres(A, rhs, P, self.rtol, x0=P @ rhs)
        self.total_iterations += self.iterations
        if info != 0:
            raise RuntimeError(f"the implicit step's GMRES did not converge "
                               f"({self.iterations} iterations)")
        return U.reshape(-1, 2), None
