"""Stationary and non-stationary Stokes in the periodic channel (eqs. 2.5-2.8, scheme 2.40).

    alpha rho (u^{n+1} - u^n)/dt - mu Lap u^{n+1} + grad p^{n+1} = f,   div u^{n+1} = 0,

alpha = 0: stationary Stokes (eq. 2.5-2.6), alpha = 1: non-stationary Stokes (eq. 2.7-2.8),
backward Euler.  The bilinear forms are plain UFL; dolfinx assembles them once, the constraint
reduction K (periodicity, walls, P1-iso-P2 pressure; :mod:`fem_rbc.flow.constraints`) is applied
with scipy.sparse, and the reduced saddle-point matrix is factorised once for the given (dt, mu):
by default (``solver="fast"``) through its Fourier blocks in x (fem_rbc.flow.fast: the operator
is invariant under 2h shifts of the periodic channel), else by MUMPS.  A step then costs two
sparse mat-vecs and one back-substitution; no FE assembly.

Parallel runs (mpirun) assemble the forms distributed over the ranks, then gather the matrices
on rank 0, which factorises and solves; the solution is broadcast.  For the 2D channels of this
project (<= 1e6 unknowns) a single-rank direct solve is the fastest choice; the iterative
alternatives are ``iterative`` (the dissertation's §2.6.2: CG on the pressure with Cahouet-Chabard
preconditioning, eqs. 2.55-2.73, fem_rbc.flow.iterative; stationary and non-stationary) and
``fieldsplit`` (Schur-complement preconditioned FGMRES, stationary only).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import dolfinx.fem
import dolfinx.fem.petsc
import numpy as np
import scipy.sparse as sp
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fem_rbc.flow.constraints import Reduction, build_reduction, pressure_reduction
from fem_rbc.flow.fast import FastSaddle
from fem_rbc.flow.iterative import stokes_cg
from fem_rbc.flow.model import FlowState, FlowTraits, Forcing
from fem_rbc.flow.spaces import FlowSpaces, trial_test
from fem_rbc.timing import Timer

SOLVERS = ("fast", "mumps", "fieldsplit", "iterative")


@dataclass(frozen=True)
class StokesParams:
    """Physical and numerical parameters of one Stokes operator (code units, see fem_rbc.units).

    mu: viscosity; rho: density; alpha: 0 stationary, 1 non-stationary; dt: time step (only
    used when alpha = 1); u_bottom/u_top: x-velocity of the walls y = 0 / y = H;
    body_force: constant f_p (force per volume), e.g. the Poiseuille pressure gradient.
    solver: ``fast`` (FFT in x, banded LU in y: fem_rbc.flow.fast), ``mumps`` (sparse LDL^T),
    ``fieldsplit`` (Schur-complement FGMRES, stationary only) or ``iterative`` (§2.6.2: Uzawa-PCG
    on the pressure, Cahouet-Chabard preconditioner, eqs. 2.55-2.73: fem_rbc.flow.iterative);
    rtol: the tolerance of the two iterative ones (relative residual; for ``iterative`` the
    preconditioned pressure residual).
    """

    mu: float
    rho: float = 1.0
    alpha: int = 0
    dt: float = 1.0
    u_bottom: float = 0.0
    u_top: float = 0.0
    body_force: tuple[float, float] = (0.0, 0.0)
    solver: str = "fast"
    rtol: float = 1e-10


def _to_scipy(A: PETSc.Mat, comm: MPI.Comm) -> sp.csr_matrix | None:
    """Gather a distributed PETSc AIJ matrix into one scipy CSR matrix on rank 0."""
    indptr, indices, data = A.getValuesCSR()
    parts = comm.gather((indptr, indices, data), root=0)
    if comm.rank != 0:
        return None
    blocks = [sp.csr_matrix((d, j, p), shape=(len(p) - 1, A.getSize()[1])) for p, j, d in parts]
    return sp.vstack(blocks).tocsr()


def assemble_scipy(form, comm: MPI.Comm) -> sp.csr_matrix | None:
    A = dolfinx.fem.petsc.assemble_matrix(dolfinx.fem.form(form))
    A.assemble()
    out = _to_scipy(A, comm)
    A.destroy()
    return out


def petsc_matrix(A: sp.csr_matrix) -> PETSc.Mat:
    A = A.tocsr()
    A.sort_indices()
    return PETSc.Mat().createAIJ(
        size=A.shape, csr=(A.indptr.astype(PETSc.IntType), A.indices.astype(PETSc.IntType),
                           A.data), comm=PETSc.COMM_SELF)


class ComponentCholesky:
    """Solves S x = b for a reduced SPD vector operator S that acts on each velocity component
    alone and equally (the unknowns are interleaved x, y per lattice node, fem_rbc.flow.
    constraints): the constant-mu Helmholtz operator of (2.31), the velocity mass.  One scalar
    block is factorised once by PETSc's own sparse Cholesky with nested-dissection ordering
    (at 41k unknowns its back-substitution measured 2.4 ms against about 5 ms for MUMPS), and
    each component is back-substituted with it.  Rank-0 linear algebra (COMM_SELF)."""

    def __init__(self, S_r: sp.csr_matrix):
        xx, yy, xy = S_r[0::2, 0::2], S_r[1::2, 1::2], S_r[0::2, 1::2]
        scale = abs(S_r).max()
        if abs(xy).max() > 1e-14 * scale or abs(xx - yy).max() > 1e-12 * scale:
            raise ValueError("the operator couples the velocity components")
        self.S = petsc_matrix(xx.tocsr())
        self.S.setOption(PETSc.Mat.Option.SPD, True)
        self.ksp = PETSc.KSP().create(PETSc.COMM_SELF)
        self.ksp.setOperators(self.S)
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType("cholesky")
        pc.setFactorSolverType("petsc")
        pc.setFactorOrdering("nd")
        self.ksp.setUp()
        self.x, self.b = self.S.createVecs()

    def solve(self, rhs_r: np.ndarray) -> np.ndarray:
        """x_r of S x_r = rhs_r (reduced, interleaved components)."""
        x_r = np.empty_like(rhs_r)
        for c in (0, 1):
            self.b.getArray()[:] = rhs_r[c::2]
            self.ksp.solve(self.b, self.x)
            x_r[c::2] = self.x.getArray()
        return x_r


class StokesSolver:
    """Factorised generalised Stokes operator of scheme 2.40 on a periodic channel.

    ``solve(f_load, u_prev)`` returns full velocity and pressure vectors (global dof order of
    ``spaces``, identical on all ranks).  ``f_load`` is a load vector on the velocity dofs (the
    FE right-hand side (f_B, v), e.g. spread immersed-boundary forces); the constant body force
    of ``params`` is added internally.
    """

    def __init__(self, spaces: FlowSpaces, params: StokesParams, comm: MPI.Comm = MPI.COMM_WORLD):
        if params.solver not in SOLVERS:
            raise ValueError(f"flow.solver must be one of {SOLVERS}, got {params.solver!r}")
        if params.solver == "fieldsplit" and params.alpha != 0:
            # measured: the selfp Schur preconditioner does not converge in 500 iterations at
            # alpha = 1 (the Schur complement then needs Cahouet-Chabard preconditioning)
            raise ValueError("flow.solver: fieldsplit supports flow.model = stokes only; use "
                             "mumps or iterative for unsteady_stokes")
        self.spaces, self.params, self.comm = spaces, params, comm
        self.timings: dict[str, float] = {}
        t0 = time.perf_counter()
        self.red: Reduction = build_reduction(spaces, params.u_bottom, params.u_top)
        u, v, p, q = trial_test(spaces)
        dx = ufl.dx
        mats = {
            "A": ufl.inner(ufl.grad(u), ufl.grad(v)) * dx,
            "M": ufl.inner(u, v) * dx,
            "B": -q * ufl.div(u) * dx,
            "Mp": p * q * dx,
        }
        if params.solver == "iterative":  # the Neumann pressure Laplacian of (2.59)/(2.69)
            mats["Ap"] = ufl.inner(ufl.grad(p), ufl.grad(q)) * dx
        self.mat = {k: assemble_scipy(f, comm) for k, f in mats.items()}
        self.timings["assemble_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        self.ksp = self.fast = self.cg = None
        if comm.rank == 0:
            self._setup_rank0()
        self.timings["factor_s"] = time.perf_counter() - t0

    # --- rank-0 linear algebra -------------------------------------------------------------
    def _setup_rank0(self) -> None:
        prm, red, m = self.params, self.red, self.mat
        self.c_mass = prm.alpha * prm.rho / prm.dt
        S_uu = prm.mu * m["A"] + self.c_mass * m["M"]
        Kt = red.K_u.T.tocsr()
        self.Kt = Kt
        self.KtM = (Kt @ m["M"]).tocsr()
        A_r = (Kt @ S_uu @ red.K_u).tocsr()
        B_r = (red.K_p.T @ m["B"] @ red.K_u).tocsr()
        self.n_ur, self.n_pr = A_r.shape[0], B_r.shape[0]
        S = sp.bmat([[A_r, B_r.T], [B_r, None]], format="csr")
        self.const_u = Kt @ (S_uu @ red.g)
        self.const_p = red.K_p.T @ (m["B"] @ red.g)
        fb = np.zeros(self.spaces.n_u)
        fb[0::2], fb[1::2] = prm.body_force
        self.body_load = m["M"] @ fb
        self.p_weight = m["Mp"] @ np.ones(self.spaces.n_p)
        self.p_weight /= self.p_weight.sum()
        self.S_r = S  # the reduced operator (scipy), for products with it
        if prm.solver == "fast":
            B_full = (pressure_reduction(self.spaces, pin=False).T @ m["B"] @ red.K_u).tocsr()
            self.fast = FastSaddle(A_r, B_full, self.spaces.grid.nx, self.spaces.grid.ny)
        elif prm.solver == "iterative":
            self.cg = stokes_cg(self)
        else:  # a PETSc copy of the operator only for the PETSc solvers
            self.S = petsc_matrix(S)
            self.x, self.b = self.S.createVecs()
            self.ksp = self._make_ksp()

    def _make_ksp(self) -> PETSc.KSP:
        ksp = PETSc.KSP().create(PETSc.COMM_SELF)
        ksp.setOperators(self.S)
        pc = ksp.getPC()
        if self.params.solver == "mumps":
            # S is symmetric (indefinite): LDL^T with PORD ordering has ~45 % fewer factor
            # entries than LU and steps 7-29 % faster (benchmarks/results/flow_solve.jsonl)
            self.S.setOption(PETSc.Mat.Option.SYMMETRIC, True)
            ksp.setType("preonly")
            pc.setType("cholesky")
            pc.setFactorSolverType("mumps")
            prefix = f"fem_rbc_stokes_{id(self)}_"
            ksp.setOptionsPrefix(prefix)
            PETSc.Options()[prefix + "mat_mumps_icntl_7"] = 4  # PORD ordering
            ksp.setFromOptions()
        else:
            ksp.setType("fgmres")
            ksp.setTolerances(rtol=self.params.rtol, atol=0.0, max_it=500)
            ksp.setGMRESRestart(200)
            pc.setType("fieldsplit")
            is_u = PETSc.IS().createStride(self.n_ur, 0, 1, comm=PETSc.COMM_SELF)
            is_p = PETSc.IS().createStride(self.n_pr, self.n_ur, 1, comm=PETSc.COMM_SELF)
            pc.setFieldSplitIS(("u", is_u), ("p", is_p))
            pc.setFieldSplitType(PETSc.PC.CompositeType.SCHUR)
            pc.setFieldSplitSchurFactType(PETSc.PC.SchurFactType.UPPER)
            pc.setFieldSplitSchurPreType(PETSc.PC.SchurPreType.SELFP)
            pc.setUp()
            ksp_u, ksp_p = pc.getFieldSplitSubKSP()
            ksp_u.setType("preonly")
            ksp_u.getPC().setType("lu")  # velocity block: one sparse Cholesky-type factor
            ksp_p.setType("preonly")
            ksp_p.getPC().setType("jacobi")
        ksp.setUp()
        return ksp

    def back_substitute(self, rhs_u: np.ndarray | float, rhs_p: np.ndarray | float
                        ) -> np.ndarray:
        """x of S x = (rhs_u, rhs_p) on rank 0, with the factorised operator."""
        if self.fast is not None:
            return self.fast.solve(rhs_u, rhs_p)
        if self.cg is not None:
            return self.cg.solve(rhs_u, rhs_p)
        b = self.b.getArray()
        b[: self.n_ur] = rhs_u
        b[self.n_ur:] = rhs_p
        self.ksp.solve(self.b, self.x)
        if self.ksp.getConvergedReason() < 0:
            reason = self.ksp.getConvergedReason()
            raise RuntimeError(f"Stokes solve failed (KSP reason {reason})")
        return self.x.getArray()

    @property
    def last_iterations(self) -> int | None:
        """CG iterations of the last solve of ``iterative`` (rank 0), else None."""
        return None if self.cg is None else self.cg.last_iterations

    def cg_status(self) -> dict:
        """Pressure-CG iterations of ``iterative`` (rank 0): the last solve's, the total and the
        mean per solve; empty for the direct solvers."""
        if self.cg is None:
            return {}
        n = self.cg.solves
        return {"CG": self.cg.last_iterations, "CG_total": self.cg.total_iterations,
                "CG_mean": self.cg.total_iterations / n if n else 0.0}

    def share(self, *arrays: np.ndarray) -> None:
        """Broadcast rank 0's results to every rank."""
        if self.comm.size > 1:
            for a in arrays:
                self.comm.Bcast(a, root=0)

    def rhs(self, f_load: np.ndarray | None, u_prev: np.ndarray | None
            ) -> tuple[np.ndarray, np.ndarray]:
        """The reduced right-hand side (rank 0) of scheme 2.40: load, body force, wall values
        and the mass term of u_prev."""
        load = self.body_load if f_load is None else self.body_load + f_load
        rhs_u = self.Kt @ load - self.const_u
        if self.c_mass and u_prev is not None:
            rhs_u += self.c_mass * (self.KtM @ u_prev)
        return rhs_u, -self.const_p

    def unreduce(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full (u, p) of a reduced solution (rank 0), mean(p) = 0 (L^2_0h)."""
        u = self.red.K_u @ x[: self.n_ur] + self.red.g
        p = self.red.K_p @ x[self.n_ur:]
        return u, p - self.p_weight @ p

    def solve(self, f_load: np.ndarray | None = None,
              u_prev: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One solve of scheme 2.40; returns (u_full, p_full) with mean(p) = 0 (L^2_0h)."""
        u = np.empty(self.spaces.n_u)
        p = np.empty(self.spaces.n_p)
        if self.comm.rank == 0:
            u[:], p[:] = self.unreduce(self.back_substitute(*self.rhs(f_load, u_prev)))
        self.share(u, p)
        return u, p

    def solve_load(self, f_load: np.ndarray | None, u_prev: np.ndarray | None = None
                   ) -> np.ndarray:
        """The linear part of scheme 2.40: the velocity of a load (and of u_prev's mass term)
        alone, with no body force and the walls at rest."""
        u = np.empty(self.spaces.n_u)
        if self.comm.rank == 0:
            rhs_u = np.zeros(self.n_ur) if f_load is None else self.Kt @ f_load
            if self.c_mass and u_prev is not None:
                rhs_u += self.c_mass * (self.KtM @ u_prev)
            u[:] = self.red.K_u @ self.back_substitute(rhs_u, 0.0)[: self.n_ur]
        self.share(u)
        return u

    def lattice_velocity(self, u_full: np.ndarray) -> np.ndarray:
        """(n_nodes, 2) velocity at the lattice nodes (node = j*nx + i) from a full vector."""
        return u_full[self.red.lattice_dof]

    def lattice_load(self, b_node: np.ndarray) -> np.ndarray:
        """Full load vector from a per-lattice-node load (n_nodes, 2) (put on master dofs)."""
        out = np.zeros(self.spaces.n_u)
        out[self.red.lattice_dof.ravel()] = b_node.ravel()
        return out


class StokesModel:
    """Stationary (alpha = 0) or non-stationary (alpha = 1) Stokes as a FlowModel
    (fem_rbc.flow.model): one back-substitution of scheme 2.40 per step.

    ``u0``: the initial velocity of a non-stationary run (default: rest)."""

    def __init__(self, solver: StokesSolver, timer: Timer, u0: np.ndarray | None = None,
                 dt: float | None = None):
        """``dt`` may differ from the operator's only for stationary Stokes (no mass term)."""
        if dt is not None and solver.params.alpha != 0 and dt != solver.params.dt:
            raise ValueError(f"dt = {dt} differs from the factorised operator's "
                             f"{solver.params.dt}")
        self.solver, self.timer, self.u0 = solver, timer, u0
        self.spaces = solver.spaces
        self.dt = solver.params.dt if dt is None else dt
        self.traits = FlowTraits(stationary=solver.params.alpha == 0, linear=True)

    @property
    def n_unknowns(self) -> int | None:
        """Reduced unknowns (rank 0; None elsewhere)."""
        return self.solver.n_ur + self.solver.n_pr if self.solver.comm.rank == 0 else None

    @property
    def setup_timings(self) -> dict[str, float]:
        """Assembly and factorisation times of the operator."""
        return self.solver.timings

    def status(self) -> dict:
        """The pressure-CG iterations of ``flow.solver: iterative`` (rank 0), else nothing."""
        return self.solver.cg_status()

    def solve(self, load: np.ndarray | None, u_prev: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        return self.solver.solve(load, u_prev)

    def response(self, load: np.ndarray) -> np.ndarray:
        """The velocity a load adds to the end of a step (linear, state-independent)."""
        return self.solver.solve_load(load)

    def marker_velocity(self, u: np.ndarray) -> np.ndarray:
        """The velocity that moves the markers after a step ending with u (u itself)."""
        return u

    def initial_state(self, forcing: Forcing | None) -> FlowState:
        """u^0: the flow of the initial forcing (stationary), or ``u0``/rest."""
        if self.traits.stationary:
            load = None if forcing is None else forcing.load(None)
            with self.timer("solve"):
                u, p = self.solve(load, None)
        else:
            u = np.zeros(self.spaces.n_u) if self.u0 is None else self.u0
            p = np.zeros(self.spaces.n_p)
        return FlowState(0.0, 0, u, p)

    def step(self, state: FlowState, forcing: Forcing | None) -> FlowState:
        """Scheme 2.40 with f = f_p + f_B, f_B the forcing's load at the end of the step."""
        load = None if forcing is None else forcing.load(state)
        with self.timer("solve"):
            u, p = self.solve(load, state.u)
        return FlowState(state.t + self.dt, state.step + 1, u, p)

    def track(self, bodies) -> None:
        """Constant viscosity: nothing follows the bodies."""

    def lattice_velocity(self, u: np.ndarray) -> np.ndarray:
        return self.solver.lattice_velocity(u)

    def lattice_load(self, b_node: np.ndarray) -> np.ndarray:
        return self.solver.lattice_load(b_node)
