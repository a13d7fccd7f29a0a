"""Fluid fields as XDMF time series (ParaView), membranes as XDMF polylines.

dolfinx 0.5's XDMFFile writes P1 data only (a P2 field silently becomes vertex values), so the
velocity is interpolated into a P1 vector space of the mesh and the pressure is written on its P1
space.  For Taylor-Hood that keeps the T_2h vertex values; the P2 midpoint values are dropped.
"""

from __future__ import annotations

from pathlib import Path

import dolfinx.fem
import numpy as np
from dolfinx.io import XDMFFile
from mpi4py import MPI

from fem_rbc import compat
from fem_rbc.flow.fields import to_function


class FluidWriter:
    def __init__(self, path: Path, spaces, comm: MPI.Comm = MPI.COMM_WORLD, append: bool = False):
        """`append` (resume): an HDF5 file of a killed run may be corrupt, so a resumed run
        writes a new part fluid.resume<k>.xdmf next to the original instead of appending."""
        if append and path.exists():
            k = 1
            while path.with_name(f"{path.stem}.resume{k}.xdmf").exists():
                k += 1
            path = path.with_name(f"{path.stem}.resume{k}.xdmf")
        self.spaces = spaces
        self.V1 = compat.lagrange_space(spaces.mesh, 1, shape=(2,))
        self.u_h = dolfinx.fem.Function(spaces.V)
        self.u1 = dolfinx.fem.Function(self.V1, name="velocity")
        self.p1 = dolfinx.fem.Function(spaces.Q, name="pressure")
        self.path = path
        self.file = XDMFFile(comm, str(path), "w")
        self.file.write_mesh(spaces.mesh)

    def write(self, u: np.ndarray, p: np.ndarray, t: float) -> None:
        to_function(u, self.spaces.V, self.u_h)
        self.u1.interpolate(self.u_h)
        to_function(p, self.spaces.Q, self.p1)
        self.file.write_function(self.u1, t)
        self.file.write_function(self.p1, t)

    def close(self) -> None:
        self.file.close()


def write_membrane_xdmf(path: Path, frames: list[tuple[float, np.ndarray]]) -> None:
    """Membrane polylines (closed rings of every cell) as an XDMF/HDF-free ASCII time series.

    frames: list of (t, X) with X of shape (n_cells, N, 2).  Written as plain XML with inline
    data (no HDF5 needed), one Grid per time in a temporal collection; opens in ParaView.
    """
    lines = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0"><Domain>',
             '<Grid Name="membranes" GridType="Collection" CollectionType="Temporal">']
    for t, X in frames:
        n_cells, n, _ = X.shape
        pts = X.reshape(-1, 2)
        seg = []
        for c in range(n_cells):
            base = c * n
            seg.extend([[base + i, base + (i + 1) % n] for i in range(n)])
        pts_txt = " ".join(f"{x:.9g} {y:.9g} 0" for x, y in pts)
        seg_txt = " ".join(f"{a} {b}" for a, b in seg)
        lines += [f'<Grid Name="m" GridType="Uniform"><Time Value="{t:.9g}"/>',
                  f'<Topology TopologyType="Polyline" NodesPerElement="2" '
                  f'NumberOfElements="{len(seg)}">',
                  f'<DataItem Format="XML" Dimensions="{len(seg)} 2">{seg_txt}</DataItem>',
                  '</Topology><Geometry GeometryType="XYZ">',
                  f'<DataItem Format="XML" Dimensions="{len(pts)} 3">{pts_txt}</DataItem>',
                  '</Geometry></Grid>']
    lines += ["</Grid></Domain></Xdmf>"]
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
