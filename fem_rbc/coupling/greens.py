"""The membrane mobility of stationary Stokes flow, J(X) A^-1 S(X), from a lattice Green's table.

Stationary Stokes (alpha = 0 in eq. 2.40) has no fluid state: the velocity is linear in the
force, u = u_bg + A^-1 S(X) F, so the velocity of the membrane nodes is

    U(X) = J(X) u_bg + M(X) F,      M(X) = J(X) A^-1 S(X)   (2M x 2M, symmetric >= 0).

A^-1 between lattice nodes is invariant under x-shifts by 2h (the symmetry of T_2h, the pressure
mesh of both elements) and periodic in x, so one table of responses to unit loads at the nodes of
two adjacent lattice columns (parities 0 and 1) gives A^-1 between any two lattice nodes:
4 (ny - 1) back-substitutions, once per operator.  M(X) is then assembled from the table for the
O(M) lattice nodes in the kernels' support, without any FE solve.  This is what makes the
linearly implicit coupling (fem_rbc.coupling.implicit, scheme "implicit") cheap.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from fem_rbc.flow.model import FlowModel


class GreensTable:
    """T[par, c_src, c_tgt, j_src, j_tgt, di]: velocity component c_tgt at lattice node
    (i_src + di, j_tgt) for a unit load on component c_src at node (i_src, j_src), i_src = par
    (mod 2).  di is the last axis: the nodes in a kernel's support are neighbours in x, so
    their entries are neighbours in memory (the gather of ``mobility`` is bound by memory
    access).

    ``window``: store only the periodic offsets |di| <= window (di taken between -nx/2 and
    nx/2), the values themselves still the full periodic response.  Exact for any set of
    markers whose supports span at most ``window`` lattice steps in x (one cell: bounded by
    half its perimeter, see ``window_for``); a wider set is refused.  None (or a window of
    half the channel or more): every offset."""

    def __init__(self, flow: FlowModel, window: int | None = None):
        """Columns from ``flow.solve`` minus the cell-free flow (stationary Stokes), or from
        ``flow.response`` (the state-independent velocity change of one step caused by a load:
        non-stationary Stokes, and the diffusion step 2.31 of the Lie splitting)."""
        if not flow.traits.constant_viscosity:
            raise ValueError("the Green's table needs a constant-viscosity flow")
        g = flow.spaces.grid
        nx, ny = g.nx, g.ny
        self.symmetric = flow.traits.linear  # a Stokes operator: M = M^T
        self.nx, self.ny = nx, ny
        self.window = window if window is not None and 2 * window + 1 < nx else None
        #: the stored offsets di (mod nx), in the order of T's last axis
        self.offsets = np.arange(nx) if self.window is None else \
            np.arange(-self.window, self.window + 1) % nx
        self.T = np.zeros((2, 2, 2, ny + 1, ny + 1, len(self.offsets)))
        if flow.traits.stationary:
            #: the cell-free flow (full vector), the u_bg of U = J u_bg + M F
            self.u_bg = flow.solve(None)[0]
            u_bg = flow.lattice_velocity(self.u_bg)

            def response(load):
                return flow.lattice_velocity(flow.solve(load)[0]) - u_bg
        else:
            self.u_bg = None

            def response(load):
                return flow.lattice_velocity(flow.response(load))
        load = np.zeros((nx * (ny + 1), 2))
        for par in (0, 1):
            for cs in (0, 1):
                for js in range(1, ny):
                    load[:] = 0.0
                    load[js * nx + par, cs] = 1.0
                    resp = response(flow.lattice_load(load)).reshape(ny + 1, nx, 2)
                    resp = np.roll(resp, -par, axis=1)  # index by di = i_tgt - i_src
                    self.T[par, cs, :, js, :, :] = resp[:, self.offsets].transpose(2, 0, 1)

    def mobility(self, W: sp.csr_matrix) -> np.ndarray:
        """M = W^T A^-1 W for the weight matrix W (n_nodes x M) of eq. 2.21/2.24; returns the
        (2M, 2M) matrix in interleaved order (2k + c).

        A^-1 is gathered from the table for the n_s lattice nodes in the kernels' support
        (one flat index per node pair, offset per component pair) and contracted with the
        sparse W on both sides.  For a Stokes operator (stationary or not) M is symmetric
        (J = S^T, A symmetric) and the (1, 0) block is the transpose of the (0, 1) block; the
        Lie splitting's response (projection after diffusion) is not symmetric."""
        W = W.tocsr()
        rows = np.nonzero(np.diff(W.indptr))[0]  # lattice nodes in the kernels' support
        Wt = W[rows].T.tocsr()  # Ws^T (M, n_s), sparse: about 16 entries per row
        nx, S, n_d = self.nx, self.ny + 1, self.T.shape[-1]
        i, j = rows % nx, rows // nx
        # flat index of T[par_b, cb, ca, j_b, j_a, di] at cb = ca = 0, laid out (b, a) in C
        # order (so that the gathered G^T needs no copy for the sparse product), di = i_a - i_b
        itype = np.int32 if self.T.size < 2**31 else np.int64
        ib, jb = i[:, None].astype(itype), j[:, None].astype(itype)
        base_t = self._offset_index(i[None, :].astype(itype) - ib)
        base_t += ((ib % 2) * (4 * S) + jb) * (S * n_d) + j[None, :].astype(itype) * n_d
        T = self.T.reshape(-1)
        m = W.shape[1]
        out = np.empty((m, 2, m, 2))
        pairs = ((0, 0), (1, 1), (0, 1)) if self.symmetric else ((0, 0), (1, 1), (0, 1), (1, 0))
        for ca, cb in pairs:
            # G^T, G[a, b]: at a (component ca) for a load at b (cb); offset by a view
            G_t = T[(2 * cb + ca) * n_d * S * S:].take(base_t)
            GW_t = Wt @ G_t  # (G Ws)^T, (M, n_s)
            out[:, ca, :, cb] = Wt @ GW_t.T
        if self.symmetric:
            out[:, 1, :, 0] = out[:, 0, :, 1].T
        return out.reshape(2 * m, 2 * m)

    def _offset_index(self, di: np.ndarray) -> np.ndarray:
        """Position on T's last axis of the offsets di = i_a - i_b (in place)."""
        nx = self.nx
        if self.window is None:
            di[di < 0] += nx
            return di
        di += nx // 2
        di %= nx
        di -= nx // 2
        if np.abs(di).max(initial=0) > self.window:
            raise ValueError(f"the markers span {int(np.abs(di).max())} lattice steps in x, "
                             f"more than the Green's table window of {self.window}")
        di += self.window
        return di


def window_for(bodies, h: float, nx: int, max_strain: float, kernel_half_width: float,
               per_cell: bool) -> int | None:
    """The table window (lattice steps) that every pair of markers the mobility meets stays
    within: one cell's markers span at most half its perimeter in x, and the strain guard
    bounds the perimeter by (1 + max_strain) N l0; plus both kernels' supports.  ``per_cell``
    (the preconditioner of ``krylov``): each cell alone; else all markers together, which only
    a scene of one cell and nothing else bounds (None: every offset)."""
    membranes = [b for b in bodies.bodies if b.kind == "membrane"] if bodies else []
    if not membranes:
        return None
    if not per_cell and (len(bodies.bodies) != 1 or len(membranes[0].X) != 1):
        return None
    perimeter = max(float(np.max(np.broadcast_to(b.params.l0, (len(b.X),)))) * b.X.shape[1]
                    for b in membranes)
    window = int(np.ceil(0.5 * (1 + max_strain) * perimeter / h + 2 * kernel_half_width)) + 2
    return window if 2 * window + 1 < nx else None
