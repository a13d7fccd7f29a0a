"""Structured periodic channel meshes made with the gmsh Python API (on rank 0), cached on disk.

The channel is [0, L] x [0, H], periodic in x, walls at y = 0 and y = H.  Resolution is given as
the dissertation gives it: *grid points per 10 um* (64 in chapters 3.2 and 5, 80 in 3.1).  That
fixes the velocity lattice spacing h = 10 um / points_per_10um.  The velocity nodes of both
elements (§2.5.1) then form the uniform lattice x_i = i h, y_j = j h that the Peskin kernels act on:

* P1-iso-P2: velocity on the fine triangulation T_h (cell size h), pressure on T_2h;
* Taylor-Hood: P2 velocity on T_2h, whose vertices and edge midpoints are the same lattice.

So both elements use the *coarse* grid (nx/2 x ny/2 squares) and P1-iso-P2 also its uniform
refinement.  All triangles are cut along the same diagonal ("Right" arrangement), so T_h is
exactly the uniform refinement of T_2h, which P1-iso-P2 needs.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_rbc import compat
from fem_rbc.grid import ChannelGrid

#: facet tags of the channel boundary
BOTTOM, TOP, LEFT, RIGHT = 1, 2, 3, 4

MESH_CACHE = Path(__file__).resolve().parent.parent / "meshes" / "cache"


def _msh_path(grid: ChannelGrid, refined: bool) -> Path:
    kind = "fine" if refined else "coarse"
    key = f"L{grid.length:g}_H{grid.height:g}_p{grid.points_per_10um}_{kind}"
    tag = hashlib.sha1(key.encode()).hexdigest()[:8]
    return MESH_CACHE / f"channel_{key}_{tag}.msh"


def _generate_msh(grid: ChannelGrid, refined: bool, path: Path) -> None:
    """Write the structured triangulation with gmsh (called on one rank only)."""
    import gmsh

    nx, ny = (grid.nx, grid.ny) if refined else (grid.nx // 2, grid.ny // 2)
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("channel")
    L, H = grid.length, grid.height
    geo = gmsh.model.geo
    p = [geo.addPoint(0, 0, 0), geo.addPoint(L, 0, 0), geo.addPoint(L, H, 0), geo.addPoint(0, H, 0)]
    bottom, right = geo.addLine(p[0], p[1]), geo.addLine(p[1], p[2])
    top, left = geo.addLine(p[3], p[2]), geo.addLine(p[0], p[3])
    loop = geo.addCurveLoop([bottom, right, -top, -left])
    surf = geo.addPlaneSurface([loop])
    for c, n in ((bottom, nx), (top, nx), (left, ny), (right, ny)):
        geo.mesh.setTransfiniteCurve(c, n + 1)
    geo.mesh.setTransfiniteSurface(surf, "Right", p)
    geo.synchronize()
    translation = [1, 0, 0, L, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    gmsh.model.mesh.setPeriodic(1, [right], [left], translation)
    gmsh.model.addPhysicalGroup(2, [surf], 1)
    for c, t in ((bottom, BOTTOM), (top, TOP), (left, LEFT), (right, RIGHT)):
        gmsh.model.addPhysicalGroup(1, [c], t)
    gmsh.model.mesh.generate(2)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.msh")  # concurrent runs: own tmp
    gmsh.write(str(tmp))
    tmp.replace(path)
    gmsh.finalize()


def channel_mesh(grid: ChannelGrid, refined: bool, comm: MPI.Comm = MPI.COMM_WORLD):
    """Load (making and caching it first if needed) the channel mesh; returns (mesh, facet_tags).

    `refined=False` gives T_2h (Taylor-Hood, and the pressure grid of P1-iso-P2), `refined=True`
    gives T_h.  gmsh runs on rank 0 only; the mesh is distributed over `comm`.
    """
    import gmsh

    grid.check()
    path = _msh_path(grid, refined)
    if comm.rank == 0 and not path.exists():
        _generate_msh(grid, refined, path)
    comm.barrier()
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    if comm.rank == 0:
        gmsh.model.add("loaded")
        gmsh.merge(str(path))
    mesh, _, facets = compat.model_to_mesh(gmsh.model, comm, 0, gdim=2)
    gmsh.finalize()
    _check_lattice(mesh, grid, refined)
    return mesh, facets


def _check_lattice(mesh, grid: ChannelGrid, refined: bool) -> None:
    """Every vertex must sit on the lattice (spacing h, or 2h for the coarse mesh); snap it
    exactly there (gmsh leaves ~1e-11 offsets), so that lattice and FE views agree to round-off."""
    step = grid.h if refined else 2 * grid.h
    x = mesh.geometry.x[:, :2] / step
    if np.abs(x - np.round(x)).max() > 1e-6:
        raise RuntimeError("mesh vertices are not on the structured lattice")
    mesh.geometry.x[:, :2] = np.round(x) * step
