"""Immersed-boundary coupling: discrete delta kernels (eq. 2.22-2.23) and lattice transfer.

Pure numpy/scipy; no dolfinx import here.
"""

from fem_rbc.ib.kernels import (
    KERNELS,
    Kernel,
    cosine4,
    delta_h,
    get_kernel,
    hat2,
    peskin4,
    roma3,
    smoothed_heaviside,
)
from fem_rbc.ib.lattice import Lattice, interpolate, spread, spread_load, weights

__all__ = [
    "KERNELS",
    "Kernel",
    "Lattice",
    "cosine4",
    "delta_h",
    "get_kernel",
    "hat2",
    "interpolate",
    "peskin4",
    "roma3",
    "smoothed_heaviside",
    "spread",
    "spread_load",
    "weights",
]
