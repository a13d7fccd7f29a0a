"""TEMPORARY: the old rewrite-everything membrane output, until fem_rbc.io.membranes lands."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem_rbc.io.fields import write_membrane_xdmf


class MembraneSeries:
    def __init__(self, folder: Path, comm, resume_t: float | None = None):
        self.folder, self.root = Path(folder), comm.rank == 0
        self.frames = []
        f, ft = self.folder / "frames.npy", self.folder / "frames_t.npy"
        if resume_t is not None and f.exists() and ft.exists():
            self.frames = [(t, x) for t, x in zip(np.load(ft).tolist(), np.load(f))
                           if t <= resume_t * (1 + 1e-12)]

    def write(self, t: float, X: np.ndarray) -> None:
        self.frames.append((t, X.copy()))

    def flush(self) -> None:
        if self.root and self.frames:
            write_membrane_xdmf(self.folder / "membranes.xdmf", self.frames)
            np.save(self.folder / "frames.npy", np.array([x for _, x in self.frames]))
            np.save(self.folder / "frames_t.npy", np.array([t for t, _ in self.frames]))

    def close(self) -> None:
        pass
