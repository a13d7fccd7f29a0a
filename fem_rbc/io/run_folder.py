"""The results folder of one run: creation rules, resolved case, summary, CSV series.

Everything a run writes goes through here (or through :mod:`fem_rbc.io.fields`), on rank 0 only.
Files that are rewritten (summary.json, checkpoints) are written atomically: temporary file, then
rename, so a crash never leaves a half-written file.  CSV rows are flushed as they are written.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mpi4py import MPI


class OutputExistsError(RuntimeError):
    pass


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class RunFolder:
    """A results folder.  mode: "new" (must not exist or be empty), "overwrite", "resume"."""

    def __init__(self, path: str | Path, mode: str = "new", comm: MPI.Comm = MPI.COMM_WORLD):
        self.path = Path(path)
        self.comm = comm
        self.root = comm.rank == 0
        exists = self.path.exists() and any(self.path.iterdir())
        if mode == "new" and exists:
            raise OutputExistsError(
                f"{self.path}: results folder exists and is not empty; use --overwrite to replace "
                "it or --resume to continue it")
        if mode == "resume" and not exists:
            raise OutputExistsError(f"{self.path}: nothing to resume (folder missing or empty)")
        comm.barrier()
        if self.root:
            if mode == "overwrite" and self.path.exists():
                shutil.rmtree(self.path)
            self.path.mkdir(parents=True, exist_ok=True)
        comm.barrier()

    def file(self, name: str) -> Path:
        return self.path / name

    def write_config(self, data: dict) -> None:
        if self.root:
            atomic_write_text(self.file("config.yaml"), yaml.safe_dump(data, sort_keys=False))

    def write_summary(self, data: dict) -> None:
        if self.root:
            text = json.dumps(_jsonable(data), indent=2) + "\n"
            atomic_write_text(self.file("summary.json"), text)

    def read_summary(self) -> dict:
        p = self.file("summary.json")
        return json.loads(p.read_text()) if p.exists() else {}


class CsvSeries:
    """Append-only CSV written by rank 0, flushed row by row.

    On resume, rows with step > `resume_step` (written after the checkpoint) are dropped first,
    so that a resumed run has neither duplicated nor missing rows.
    """

    def __init__(self, path: Path, columns: list[str], comm: MPI.Comm = MPI.COMM_WORLD,
                 resume_step: int | None = None):
        self.columns = columns
        self.root = comm.rank == 0
        self._fh = None
        if not self.root:
            return
        if resume_step is not None and path.exists():
            with path.open() as fh:
                rows = list(csv.reader(fh))
            kept = [r for r in rows[1:] if r and int(r[0]) <= resume_step]
            with path.open("w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(columns)
                w.writerows(kept)
            self._fh = path.open("a", newline="")
        else:
            self._fh = path.open("w", newline="")
            csv.writer(self._fh).writerow(columns)
            self._fh.flush()
        self._w = csv.writer(self._fh)

    def write(self, rows: list[list[Any]]) -> None:
        if self.root:
            for r in rows:
                self._w.writerow([repr(float(x)) if isinstance(x, (float, np.floating)) else x
                                  for x in r])
            self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
