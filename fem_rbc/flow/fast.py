"""A fast direct solver for operators of the structured periodic channel (``flow.solver: fast``).

Every constant-coefficient operator of this project is assembled on a uniform structured mesh that
is periodic in x, so after the constraint reduction (fem_rbc.flow.constraints) it commutes with
the shift by one coarse cell (2h in x).  Grouping the unknowns into the ``n_col`` columns of that
shift, the matrix is block circulant,

    (S x)_I = sum_s C_s x_{I+s}      (I, s mod n_col),

and the discrete Fourier transform in x turns it into ``n_col`` independent blocks

    S_k = sum_s C_s exp(2 pi i k s / n_col),     k = 0 .. n_col - 1,

one per wavenumber, each a problem in y alone: with the unknowns of a column ordered by their
height the blocks are banded.  A real S needs only k = 0 .. n_col/2 (S_{n_col-k} is the complex
conjugate), so a solve is one real FFT, n_col/2 + 1 banded solves (block LU, batched over the
wavenumbers) and one inverse FFT.  This is the structure the dissertation's FISHPAK solver
used (§2.6.2).

Pure numpy/scipy: the callers give the matrix and, for every unknown, its column and a key that
orders it in y (fem_rbc.flow.stokes builds them from the lattice).  The shift invariance is
checked, not assumed: a matrix that is not block circulant is refused with ValueError.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class CirculantBanded:
    """Factors of the Fourier blocks of a real block-circulant sparse matrix S (module doc).

    ``column[u]`` in [0, n_col): the x column of unknown u; ``key[u]``: its order within the
    column (every column must hold the same set of keys, once each).  ``pin_key``: S has the
    one-dimensional null space of a constant in the unknowns of ``pin_key``'s kind (the pressure
    of an enclosed flow); then the k = 0 block fixes the unknown of that key to zero and a
    right-hand side must be compatible (orthogonal to the null space).  ``tol``: the relative
    deviation from shift invariance accepted (round-off of the assembly).

    Ordered by key, each Fourier block is banded (half-bandwidths kl, ku), hence block
    tridiagonal in blocks of max(kl, ku) unknowns; all n_col/2 + 1 of them are factorised and
    solved at once by block LU (numpy batched over k, a loop over the blocks in y).  Block LU
    pivots only inside a diagonal block, so the factorisation is verified once on a random
    right-hand side (relative residual <= 1e-9) and refused otherwise.
    """

    def __init__(self, S: sp.spmatrix, column: np.ndarray, key: np.ndarray, n_col: int,
                 pin_key: int | None = None, tol: float = 1e-11):
        self.n, self.n_col = S.shape[0], n_col
        self.perm, self.keys = _columns(np.asarray(column), np.asarray(key), n_col)
        self.m = self.perm.shape[1]
        local = np.empty(self.n, dtype=np.int64)
        local[self.perm] = np.arange(self.m)[None, :]
        s, a, b, v = _first_block_row(sp.coo_matrix(S), np.asarray(column), local, n_col)
        _check_circulant(S, self.perm, s, a, b, v, tol)
        self.kl, self.ku = max(int((a - b).max()), 0), max(int((b - a).max()), 0)
        self.pin = None if pin_key is None else self._pin_index(pin_key)
        k = np.arange(self.n_k)[:, None]
        vals = v[None, :] * np.exp(2j * np.pi * k * s[None, :] / n_col)
        self.blocks = BlockTridiagonal(a, b, vals, self.m, max(self.kl, self.ku, 1), self.pin)
        self._verify(S)

    @property
    def n_k(self) -> int:
        return self.n_col // 2 + 1

    def _pin_index(self, pin_key: int) -> int:
        pin = int(np.searchsorted(self.keys, pin_key))
        if pin >= self.m or self.keys[pin] != pin_key:
            raise ValueError(f"no unknown has the pinned key {pin_key}")
        return pin

    def _verify(self, S: sp.spmatrix) -> None:
        rhs = S @ np.random.default_rng(0).standard_normal(self.n)  # compatible by construction
        res = np.abs(S @ self.solve(rhs) - rhs).max() / np.abs(rhs).max()
        if not res <= 1e-9:
            raise np.linalg.LinAlgError(f"the Fourier-block factorisation is inaccurate "
                                        f"(relative residual {res:.1e}); use flow.solver mumps")

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """x of S x = rhs (rhs of shape (n,) or (n, n_rhs), real)."""
        X = np.fft.rfft(rhs[self.perm], axis=0)  # (n_k, m[, n_rhs])
        if self.pin is not None:
            X[0, self.pin] = 0.0
        shape = X.shape
        X = self.blocks.solve(X.reshape(self.n_k, self.m, -1))
        out = np.empty(rhs.shape)
        out[self.perm] = np.fft.irfft(X.reshape(shape), n=self.n_col, axis=0)
        return out


class BlockTridiagonal:
    """Block LU of n_k block-tridiagonal complex matrices of one sparsity, batched over k.

    Entry e sits at (a[e], c[e]) of every matrix with value vals[k, e]; blocks of ``bs``
    unknowns (bs >= the half-bandwidths), the last padded with the identity.  ``pin``: row and
    column ``pin`` of matrix k = 0 become the identity's.  Factorisation (D_L the diagonal,
    E_L the sub-, F_L the super-diagonal blocks):

        P_0 = D_0,  P_L = D_L - E_L P_{L-1}^{-1} F_{L-1};
        y_L = P_L^{-1} b_L - (P_L^{-1} E_L) y_{L-1},   x_L = y_L - (P_L^{-1} F_L) x_{L+1}.
    """

    def __init__(self, a: np.ndarray, c: np.ndarray, vals: np.ndarray, m: int, bs: int,
                 pin: int | None = None):
        self.m, self.bs, self.nb = m, bs, -(-m // bs)
        E, D, F = self._blocks(a, c, vals, pin)
        P_inv = np.empty_like(D)
        P_inv[0] = np.linalg.inv(D[0])
        for L in range(1, self.nb):
            P_inv[L] = np.linalg.inv(D[L] - E[L] @ (P_inv[L - 1] @ F[L - 1]))
        self.P_inv, self.G, self.H = P_inv, P_inv @ E, P_inv[:-1] @ F[:-1]

    def _blocks(self, a, c, vals, pin):
        """(E, D, F), each (nb, n_k, bs, bs)."""
        bs, nb, n_k = self.bs, self.nb, vals.shape[0]
        la, d = a // bs, c // bs - a // bs
        if np.abs(d).max() > 1:
            raise ValueError("the band is wider than the block size")
        if pin is not None:
            vals = vals.copy()
            vals[0, (a == pin) | (c == pin)] = 0.0
        flat = (((d + 1) * nb + la) * bs + a % bs) * bs + c % bs
        gather = sp.csr_matrix((np.ones(len(a)), (flat, np.arange(len(a)))),
                               shape=(3 * nb * bs * bs, len(a)))
        T = (gather @ vals.T).T.reshape(n_k, 3, nb, bs, bs).transpose(1, 2, 0, 3, 4).copy()
        pad = np.arange(self.m, nb * bs) - (nb - 1) * bs
        T[1, -1][:, pad, pad] = 1.0
        if pin is not None:
            T[1, pin // bs, 0, pin % bs, pin % bs] = 1.0
        return T[0], T[1], T[2]

    def solve(self, X: np.ndarray) -> np.ndarray:
        """Solutions of the n_k systems for X of shape (n_k, m, n_rhs)."""
        n_k, m, r = X.shape
        Xp = np.zeros((n_k, self.nb * self.bs, r), dtype=complex)
        Xp[:, :m] = X
        Y = self.P_inv @ Xp.reshape(n_k, self.nb, self.bs, r).transpose(1, 0, 2, 3)
        G, H = self.G, self.H
        for L in range(1, self.nb):
            Y[L] -= G[L] @ Y[L - 1]
        for L in range(self.nb - 2, -1, -1):
            Y[L] -= H[L] @ Y[L + 1]
        return Y.transpose(1, 0, 2, 3).reshape(n_k, -1, r)[:, :m]


def _columns(column: np.ndarray, key: np.ndarray, n_col: int) -> tuple[np.ndarray, np.ndarray]:
    """perm (n_col, m): perm[I, a] = the unknown of column I with the a-th smallest key."""
    n = len(column)
    if n % n_col or column.min() < 0 or column.max() >= n_col:
        raise ValueError("the unknowns do not split into equal columns")
    order = np.lexsort((key, column)).reshape(n_col, n // n_col)
    keys = key[order]
    if (column[order] != np.arange(n_col)[:, None]).any() or (keys != keys[0]).any() \
            or (np.diff(keys[0]) <= 0).any():
        raise ValueError("the columns do not hold the same unknowns")
    return order, keys[0]


def _first_block_row(S: sp.coo_matrix, column, local, n_col):
    """(shift, local row, local column, value) of the entries of block row 0: the C_s."""
    sel = column[S.row] == 0
    r, c, v = S.row[sel], S.col[sel], S.data[sel]
    return (column[c] % n_col).astype(np.int64), local[r], local[c], v.astype(float)


def _check_circulant(S, perm, s, a, b, v, tol) -> None:
    """Refuse S unless it equals the block-circulant matrix of its first block row."""
    n_col = perm.shape[0]
    rows = perm[:, a].ravel()
    cols = perm[(np.arange(n_col)[:, None] + s[None, :]) % n_col, b[None, :]].ravel()
    S_c = sp.csr_matrix((np.tile(v, n_col), (rows, cols)), shape=S.shape)
    scale = abs(S).max()
    dev = abs(sp.csr_matrix(S) - S_c).max() if scale > 0 else 0.0
    if dev > tol * scale:
        raise ValueError(f"the operator is not invariant under the column shift (relative "
                         f"deviation {dev / scale:.2e}): flow.solver fast needs a uniform "
                         f"periodic channel mesh")


def velocity_layout(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """(column, key) of the reduced velocity unknowns of fem_rbc.flow.constraints: node
    (j - 1) nx + i of the interior lattice rows j = 1 .. ny - 1, both components interleaved.
    Column i // 2 (the coarse cell), key 8 j + 1 + 2 (i % 2) + c (ordered in y)."""
    r = np.arange(2 * nx * (ny - 1))
    node, c = r // 2, r % 2
    i, j = node % nx, node // nx + 1
    return i // 2, 8 * j + 1 + 2 * (i % 2) + c


def pressure_layout(ncx: int, ncy: int) -> tuple[np.ndarray, np.ndarray]:
    """(column, key) of the unpinned coarse pressure unknowns, index cj ncx + ci: column ci,
    key 8 (2 cj), below the velocity keys of the same height."""
    q = np.arange(ncx * (ncy + 1))
    return q % ncx, 16 * (q // ncx)


class FastSaddle:
    """The reduced Stokes saddle point [[A_r, B_r^T], [B_r, 0]] of fem_rbc.flow.stokes with its
    pinned pressure node (coarse node 0) solved through the unpinned, block-circulant operator.

    Without the pin the constant pressure spans the null space and B_r's rows sum to zero
    (the coarse P1 basis is a partition of unity; the reduced velocities vanish on the walls
    and are periodic).  A pinned right-hand side (f, g') is completed by g_0 = -sum g', which
    makes it compatible; the unpinned solution then satisfies every pinned equation, and its
    pressure shifted to p_0 = 0 is the pinned solution."""

    def __init__(self, A_r: sp.spmatrix, B_full: sp.spmatrix, nx: int, ny: int):
        self.n_ur = A_r.shape[0]
        S = sp.bmat([[A_r, B_full.T], [B_full, None]], format="csr")
        cu, ku = velocity_layout(nx, ny)
        cp, kp = pressure_layout(nx // 2, ny // 2)
        self.solver = CirculantBanded(S, np.r_[cu, cp], np.r_[ku, kp], nx // 2, pin_key=0)

    def solve(self, rhs_u: np.ndarray | float, rhs_p: np.ndarray | float) -> np.ndarray:
        """x = (u_r, p_r) of the pinned system (p_r without coarse node 0)."""
        n_pr = self.solver.n - self.n_ur - 1
        g = np.broadcast_to(rhs_p, (n_pr,))
        b = np.empty(self.solver.n)
        b[: self.n_ur] = rhs_u
        b[self.n_ur] = -g.sum()
        b[self.n_ur + 1:] = g
        x = self.solver.solve(b)
        x[self.n_ur + 1:] -= x[self.n_ur]
        return np.delete(x, self.n_ur)

