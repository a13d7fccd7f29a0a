"""Lagrangian bodies immersed in the flow (pure numpy, no dolfinx).

A :class:`Body` is a set of markers X (unwrapped in x) with the forces it exerts on the fluid,
an optional force Jacobian for implicit couplings, its own guards, its output rows and its
checkpoint state.  :class:`BodySet` joins bodies into one marker array for the transfer
(eqs. 2.21, 2.24); spring membranes (§2.2, :mod:`fem_rbc.bodies.membrane`) are the first kind.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from fem_rbc.guards import Guards


class Body(Protocol):
    kind: str

    @property
    def markers(self) -> np.ndarray: ...  # (M, 2), the same array object for one state

    def forces(self) -> np.ndarray: ...  # (M, 2) forces on the fluid

    def force_blocks(self) -> Sequence[np.ndarray]: ...  # dF/dX, one square block per cell

    def moved(self, U: np.ndarray, dt: float) -> Body: ...  # X + dt U (eq. 2.25)

    def check(self, guards: Guards, height: float) -> str | None: ...

    def checkpoint_state(self) -> dict[str, np.ndarray]: ...


@dataclass(frozen=True)
class BodySet:
    """All bodies of a scene, their markers stacked in body order."""

    bodies: tuple[Body, ...]
    markers: np.ndarray = field(init=False, repr=False, compare=False)
    offsets: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        sizes = [len(b.markers) for b in self.bodies]
        object.__setattr__(self, "offsets", np.cumsum([0, *sizes]))
        X = self.bodies[0].markers if len(self.bodies) == 1 else \
            np.concatenate([b.markers for b in self.bodies])
        object.__setattr__(self, "markers", X)

    def _split(self, A: np.ndarray) -> list[np.ndarray]:
        return [A[a:b] for a, b in zip(self.offsets[:-1], self.offsets[1:])]

    def forces(self) -> np.ndarray:
        parts = [b.forces() for b in self.bodies]
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def force_blocks(self) -> list[np.ndarray]:
        return [blk for b in self.bodies for blk in b.force_blocks()]

    def moved(self, U: np.ndarray, dt: float) -> BodySet:
        return BodySet(tuple(b.moved(u, dt) for b, u in zip(self.bodies, self._split(U))))

    def check(self, guards: Guards, height: float) -> str | None:
        for b in self.bodies:
            cause = b.check(guards, height)
            if cause:
                return cause
        return None

    def of_kind(self, kind: str) -> list[Body]:
        return [b for b in self.bodies if b.kind == kind]
