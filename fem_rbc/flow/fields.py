"""Moving between global solution vectors (numpy, same on all ranks) and dolfinx objects."""

from __future__ import annotations

import dolfinx.fem
import dolfinx.fem.petsc
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fem_rbc.flow.spaces import gather_owned


def global_dofs(space) -> np.ndarray:
    """Global unknown indices of the local (owned + ghost) dofs of `space`, in local order."""
    imap = space.dofmap.index_map
    bs = space.dofmap.index_map_bs
    blocks = imap.local_to_global(np.arange(imap.size_local + imap.num_ghosts, dtype=np.int32))
    return (bs * np.asarray(blocks)[:, None] + np.arange(bs)[None, :]).ravel()


def to_function(vec: np.ndarray, space, out: dolfinx.fem.Function | None = None):
    """dolfinx Function on `space` holding the global vector `vec`."""
    f = dolfinx.fem.Function(space) if out is None else out
    f.x.array[:] = vec[global_dofs(space)]
    return f


def assemble_load(form, space, comm: MPI.Comm = MPI.COMM_WORLD) -> np.ndarray:
    """Assemble a linear form on `space` into a global numpy vector (on every rank)."""
    b = dolfinx.fem.petsc.assemble_vector(dolfinx.fem.form(form))
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    out = gather_owned(comm, b.getArray().copy())
    b.destroy()
    return out


def integrate(expr, mesh) -> float:
    """Integral of a scalar UFL expression over the mesh (all ranks)."""
    local = dolfinx.fem.assemble_scalar(dolfinx.fem.form(expr * ufl.dx(domain=mesh)))
    return mesh.comm.allreduce(local, op=MPI.SUM)
