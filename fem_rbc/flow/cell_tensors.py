"""The excess viscous term 2 (w D(u), D(v)) of eq. 2.76 applied cell by cell, without assembly.

E(w) u is linear in the nodal excess w = mu - mu_out and in u, so on each (affine) cell it is
one fixed third-order element tensor,

    (E(w) u)_a = sum_K sum_{k, b} T_K[k, a, b] w_k u_b,
    T_K[k, a, b] = 2 int_K phi_k D(psi_a) : D(psi_b) dx,

with phi_k the scalar Lagrange basis of w and psi_a = phi_n e_c (a = 2 n + c, the blocked local
order of dolfinx) the vector basis of u.  T_K depends only on the cell's shape and on where its
local dofs sit, so the cells of the structured channel mesh fall into a handful of groups that
share one tensor.  Only cells where w is not zero contribute: about the cells' own area, a small
part of the channel.  The basis is built on each group's own dof coordinates (the Lagrange
polynomials that are 1 at one dof and 0 at the others), so the local order is dolfinx's by
construction.  The result equals the UFL form's assembly to round-off
(tests/flow/test_cell_tensors.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fem_rbc import compat


def _monomials(p: np.ndarray, degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Values and x-, y-derivatives of the monomials x^i y^j, i + j <= degree, at p (n, 2):
    three (n, m) arrays."""
    powers = [(i, d - i) for d in range(degree + 1) for i in range(d, -1, -1)]
    x, y = p[:, 0:1], p[:, 1:2]
    val = np.hstack([x**i * y**j for i, j in powers])
    dx = np.hstack([i * x ** max(i - 1, 0) * y**j for i, j in powers])
    dy = np.hstack([j * x**i * y ** max(j - 1, 0) for i, j in powers])
    return val, dx, dy


def _triangle_rule(vertices: np.ndarray, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature points (q, 2) and weights (q,) exact to ``degree`` on a triangle (3, 2)."""
    import basix

    ref, wts = basix.make_quadrature(basix.CellType.triangle, degree)
    J = np.column_stack([vertices[1] - vertices[0], vertices[2] - vertices[0]])
    return vertices[0] + ref @ J.T, wts * abs(np.linalg.det(J))


def element_tensor(w_nodes: np.ndarray, u_nodes: np.ndarray, vertices: np.ndarray,
                   deg_w: int, deg_u: int) -> np.ndarray:
    """T[k, a, b] = 2 int phi_k D(psi_a) : D(psi_b) on the triangle ``vertices`` (3, 2), for
    the Lagrange bases of degree deg_w at w_nodes and deg_u at u_nodes (a = 2 n + c)."""
    xq, wq = _triangle_rule(vertices, deg_w + 2 * (deg_u - 1))
    phi = _monomials(xq, deg_w)[0] @ np.linalg.inv(_monomials(w_nodes, deg_w)[0])  # (q, k)
    C = np.linalg.inv(_monomials(u_nodes, deg_u)[0])
    _, mx, my = _monomials(xq, deg_u)
    grad = np.stack([mx @ C, my @ C], axis=-1)  # (q, n, j): d phi_n / d x_j
    n = u_nodes.shape[0]
    G = np.zeros((len(xq), n, 2, 2, 2))  # (q, n, c, i, j): grad(phi_n e_c)[i, j]
    for c in (0, 1):
        G[:, :, c, c, :] = grad
    D = 0.5 * (G + G.swapaxes(-1, -2)).reshape(len(xq), 2 * n, 2, 2)
    return 2.0 * np.einsum("q,qk,qaij,qbij->kab", wq, phi, D, D)


@dataclass
class CellTensors:
    """The element tensors of E(w) on the local (owned) cells, grouped by shape: ``group[K]``
    the group of cell K, ``T[g]`` its tensor, ``w_dofs`` (cells, k) and ``u_dofs`` (cells, a)
    the local dofs of w and of the blocked u."""

    group: np.ndarray
    T: list[np.ndarray]
    w_dofs: np.ndarray
    u_dofs: np.ndarray

    def __post_init__(self) -> None:
        n_cells, k = self.w_dofs.shape
        #: cells x w-dofs incidence, to find the cells a nonzero w touches by one product
        self.incidence = sp.csr_matrix(
            (np.ones(self.w_dofs.size), self.w_dofs.ravel(), np.arange(0, n_cells * k + 1, k)),
            shape=(n_cells, int(self.w_dofs.max(initial=-1)) + 1))
        self.T_flat = [T.reshape(len(T), -1) for T in self.T]

    def apply(self, w: np.ndarray, u: np.ndarray, out: np.ndarray) -> None:
        """Add E(w) u to ``out`` (local arrays: w on W's dofs, u and out on V's, ghosts
        included), from the cells where w is not zero."""
        active = np.flatnonzero(self.incidence @ (w[: self.incidence.shape[1]] != 0.0))
        groups = self.group[active]
        for g, T in enumerate(self.T_flat):
            cells = active[groups == g]
            if cells.size == 0:
                continue
            ud = self.u_dofs[cells]
            Tw = (w[self.w_dofs[cells]] @ T).reshape(len(cells), ud.shape[1], ud.shape[1])
            r = np.matmul(Tw, u[ud][:, :, None])[:, :, 0]  # sum_k w_k T[k] u, per cell
            np.add.at(out, ud.ravel(), r.ravel())


def _local_dofs(space) -> np.ndarray:
    """(owned cells, dofs) local dof indices (blocked spaces: bs n + c, dolfinx's order)."""
    nodes = compat.cell_dofs(space)
    bs = space.dofmap.index_map_bs
    if bs == 1:
        return nodes
    return (bs * nodes[:, :, None] + np.arange(bs)).reshape(len(nodes), -1)


def cell_tensors(W, V, deg_w: int, deg_u: int) -> CellTensors:
    """The grouped element tensors of E(w) for w in the scalar space W and u in the vector
    space V (both nodal Lagrange on the same affine triangle mesh)."""
    mesh = V.mesh
    verts = mesh.geometry.x[compat.cell_vertices(mesh)][:, :3, :2]  # (cells, 3, 2)
    n_cells = len(verts)
    w_dofs, u_dofs = _local_dofs(W), _local_dofs(V)
    xw = W.tabulate_dof_coordinates()[:, :2][w_dofs]  # (cells, k, 2)
    xu = V.tabulate_dof_coordinates()[:, :2][u_dofs[:, ::2] // 2]  # (cells, n, 2)
    scale = np.abs(verts[0, 1] - verts[0, 0]).max() if n_cells else 1.0
    rel = np.concatenate([verts, xw, xu], axis=1) - verts[:, :1]
    keys = np.round(rel.reshape(n_cells, -1) / scale * 1e6).astype(np.int64)
    _, first, group = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    T = [element_tensor(rel[c, 3:3 + w_dofs.shape[1]] / scale,
                        rel[c, 3 + w_dofs.shape[1]:] / scale, rel[c, :3] / scale, deg_w, deg_u)
         for c in first]
    return CellTensors(group.ravel(), T, w_dofs, u_dofs)
