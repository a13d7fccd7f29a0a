"""Membrane time series, appended frame by frame: membranes.xdmf (XML) + membranes.bin (raw data).

Layout (format version 1):

* membranes.bin: at offset 0 the ring connectivity, int32 little-endian, shape (n_cells, N + 1)
  (cell c is the closed polyline c*N, c*N + 1, ..., c*N + N - 1, c*N); then one block per frame,
  the points X.reshape(-1, 2) as float64 little-endian.  Nothing is ever rewritten.
* membranes.xdmf: an XDMF 3 temporal collection, one Uniform Grid per line, each a Polyline
  topology (one closed ring per cell) and an XY geometry, both DataItems Format="Binary" with the
  byte offset in Seek.  A new frame is appended by overwriting the closing tags (their offset is
  kept in memory) with the new Grid lines plus the closing tags, so the cost of a frame does not
  depend on how many came before.  Times are written with 17 significant digits (exact).
* The geometry DataItem starts with a comment naming its file and offset: VTK's Xdmf2 reader
  (vtkXdmfReader) caches a grid's points under the DataItem's first text node, which is the same
  file name for every frame; the comment makes it unique.  Xdmf3 (ParaView's default) and
  ElementTree read only the text ("membranes.bin"), comments are not part of it.
* Xdmf3 parses Seek with atoi (a 32-bit int), so once a data file passes MAX_SEEK bytes the next
  frames go to membranes.1.bin, membranes.2.bin, ...

Only rank 0 writes; on other ranks every method is a no-op.  A run killed after a flush but
before its checkpoint leaves frames that the resumed run will write again: `resume_t` drops them
(and any torn line or unreferenced data of a kill in the middle of a flush).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mpi4py import MPI

XML_NAME = "membranes.xdmf"
MAX_SEEK = 2**31 - 1
SIGNATURE = "<!-- fem_rbc membrane series 1"
HEADER = ('<?xml version="1.0" ?>\n'
          f'{SIGNATURE}: one Grid per line, data in membranes*.bin, see fem_rbc.io.membranes -->\n'
          '<Xdmf Version="3.0">\n<Domain>\n'
          '<Grid Name="membranes" GridType="Collection" CollectionType="Temporal">\n')
CLOSING = "</Grid>\n</Domain>\n</Xdmf>\n"
_BINARY = 'Format="Binary" Endian="Little"'
FRAME = ('<Grid Name="membranes" GridType="Uniform"><Time Value="{t:.16e}"/>'
         '<Topology TopologyType="Polyline" NodesPerElement="{nodes}" NumberOfElements="{cells}">'
         f'<DataItem {_BINARY} NumberType="Int" Precision="4" Seek="0" '
         'Dimensions="{cells} {nodes}">membranes.bin</DataItem></Topology>'
         '<Geometry GeometryType="XY">'
         f'<DataItem {_BINARY} NumberType="Float" Precision="8" Seek="{{seek}}" '
         'Dimensions="{points} 2"><!--{data}@{seek}-->{data}</DataItem></Geometry></Grid>\n')
_FRAME_RE = re.compile(
    r'<Grid Name="membranes" GridType="Uniform"><Time Value="(?P<t>[^"]+)"/><Topology '
    r'TopologyType="Polyline" NodesPerElement="(?P<nodes>\d+)" NumberOfElements="(?P<cells>\d+)">'
    r'.*?<Geometry GeometryType="XY"><DataItem [^>]*Seek="(?P<seek>\d+)" '
    r'Dimensions="(?P<points>\d+) 2"><!--[^>]*-->(?P<data>[^<]+)</DataItem></Geometry></Grid>\n')


def data_name(part: int) -> str:
    """File name of data part `part` (0: membranes.bin)."""
    return "membranes.bin" if part == 0 else f"membranes.{part}.bin"


def _part_of(name: str) -> int:
    return 0 if name == "membranes.bin" else int(name.split(".")[1])


def connectivity(n_cells: int, n: int) -> np.ndarray:
    """Closed rings: row c is c*N, ..., c*N + N - 1, c*N (int32, shape (n_cells, N + 1))."""
    ring = np.arange(n_cells * n, dtype="<i4").reshape(n_cells, n)
    return np.ascontiguousarray(np.hstack([ring, ring[:, :1]]))


@dataclass
class _Frame:
    t: float
    part: int
    seek: int
    nbytes: int
    end: int  # byte offset in the XML just after this frame's line


@dataclass
class _Layout:
    frames: list[_Frame]
    shape: tuple[int, int] | None  # (n_cells, N)


def _scan(xml: Path) -> _Layout | None:
    """The frames of a membranes.xdmf in this module's format (None if it is not one); stops at
    the first line that is not a complete frame (closing tags, or a line torn by a kill)."""
    text = xml.read_bytes()
    if not text.startswith(HEADER.encode()):
        return None
    pos, frames, shape = len(HEADER), [], None
    while True:
        nl = text.find(b"\n", pos)
        m = _FRAME_RE.fullmatch(text[pos:nl + 1].decode("ascii", "replace")) if nl >= 0 else None
        if m is None:
            return _Layout(frames, shape)
        cells, nodes = int(m["cells"]), int(m["nodes"])
        shape = (cells, nodes - 1)
        frames.append(_Frame(float(m["t"]), _part_of(m["data"]), int(m["seek"]),
                             16 * int(m["points"]), nl + 1))
        pos = nl + 1


def _kept(t: float, resume_t: float) -> bool:
    """Was the frame at t written before the checkpoint at resume_t (same float, so exact)?"""
    return t <= resume_t + 1e-12 * abs(resume_t)


def read_membrane_frames(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t (n,), X (n, n_cells, N, 2)) from a run folder's membranes.xdmf (+ its data files), or
    from the frames.npy / frames_t.npy of folders written before this format."""
    folder = Path(folder)
    layout = _scan(folder / XML_NAME) if (folder / XML_NAME).exists() else None
    if layout is None:
        f, ft = folder / "frames.npy", folder / "frames_t.npy"
        if f.exists() and ft.exists():
            return np.load(ft), np.load(f)
        raise FileNotFoundError(f"{folder}: no membrane frames ({XML_NAME} or frames.npy)")
    if not layout.frames:
        return np.zeros(0), np.zeros((0, 0, 0, 2))
    n_cells, n = layout.shape
    X = np.empty((len(layout.frames), n_cells, n, 2))
    maps: dict[int, np.ndarray] = {}
    for k, fr in enumerate(layout.frames):
        if fr.part not in maps:
            maps[fr.part] = np.memmap(folder / data_name(fr.part), dtype="u1", mode="r")
        X[k] = maps[fr.part][fr.seek:fr.seek + fr.nbytes].view("<f8").reshape(n_cells, n, 2)
    return np.array([fr.t for fr in layout.frames]), X


class MembraneSeries:
    """Append-only membrane time series in `folder` (membranes.xdmf + membranes*.bin).

    `write(t, X)` appends a frame (X: (n_cells, N, 2)); `flush()` makes the files consistent and
    readable (call it at each checkpoint); `close()` flushes and closes.  `resume_t`: continue an
    existing series, dropping its frames with t > resume_t; None starts a new one.
    """

    def __init__(self, folder: Path, comm: MPI.Comm = MPI.COMM_WORLD,
                 resume_t: float | None = None):
        self.folder = Path(folder)
        self.root = comm.rank == 0
        self.n_frames = 0
        self._shape: tuple[int, int] | None = None
        self._pending: list[str] = []
        self._xml = self._bin = None
        self._part = 0
        self._tail = 0  # offset of the closing tags in the XML
        if not self.root:
            return
        xml = self.folder / XML_NAME
        layout = _scan(xml) if resume_t is not None and xml.exists() else None
        if layout is not None:
            layout.frames = [f for f in layout.frames if _kept(f.t, resume_t)]
        if layout is not None and layout.frames:
            self._continue(layout)
            return
        self._start_fresh()
        if resume_t is not None and layout is None:
            self._import_legacy(resume_t)

    # -- opening ------------------------------------------------------------------------------
    def _remove_data_files(self, keep_upto: int = -1) -> None:
        for p in self.folder.glob("membranes*.bin"):
            if re.fullmatch(r"membranes(\.\d+)?\.bin", p.name) and _part_of(p.name) > keep_upto:
                p.unlink()

    def _start_fresh(self) -> None:
        self._remove_data_files()
        (self.folder / XML_NAME).unlink(missing_ok=True)
        self.folder.mkdir(parents=True, exist_ok=True)

    def _continue(self, layout: _Layout) -> None:
        last = layout.frames[-1]
        self._shape, self.n_frames, self._part = layout.shape, len(layout.frames), last.part
        self._remove_data_files(keep_upto=last.part)
        self._bin = open(self.folder / data_name(last.part), "r+b")
        self._bin.truncate(last.seek + last.nbytes)
        self._bin.seek(0, 2)
        self._xml = open(self.folder / XML_NAME, "r+b")
        self._tail = last.end
        self._write_tail("")

    def _import_legacy(self, resume_t: float) -> None:
        """Resuming a run from before this format: carry its frames.npy over (t <= resume_t)."""
        f, ft = self.folder / "frames.npy", self.folder / "frames_t.npy"
        if not (f.exists() and ft.exists()):
            return
        for t, X in zip(np.load(ft), np.load(f)):
            if _kept(float(t), resume_t):
                self.write(float(t), X)
        self.flush()

    def _open_new(self, shape: tuple[int, int]) -> None:
        self._shape = shape
        self._bin = open(self.folder / data_name(0), "wb")
        self._bin.write(connectivity(*shape).tobytes())
        self._xml = open(self.folder / XML_NAME, "w+b")
        self._xml.write(HEADER.encode())
        self._tail = len(HEADER)
        self._write_tail("")

    # -- writing ------------------------------------------------------------------------------
    def write(self, t: float, X: np.ndarray) -> None:
        """Append the frame X (n_cells, N, 2) at time t."""
        if not self.root:
            return
        X = np.asarray(X)
        if X.ndim != 3 or X.shape[2] != 2:
            raise ValueError(f"membrane frame of shape {X.shape}: expected (n_cells, N, 2)")
        if self._shape is None:
            self._open_new(X.shape[:2])
        elif X.shape[:2] != self._shape:
            raise ValueError(f"membrane frame of shape {X.shape}: this series has "
                             f"{self._shape[0]} cells of {self._shape[1]} nodes")
        if self._bin.tell() > MAX_SEEK:
            self._bin.close()
            self._part += 1
            self._bin = open(self.folder / data_name(self._part), "wb")
        seek = self._bin.tell()
        self._bin.write(np.ascontiguousarray(X, dtype="<f8").tobytes())
        n_cells, n = self._shape
        self._pending.append(FRAME.format(t=float(t), nodes=n + 1, cells=n_cells,
                                          points=n_cells * n, seek=seek,
                                          data=data_name(self._part)))
        self.n_frames += 1

    def _write_tail(self, lines: str) -> None:
        """Write `lines` + the closing tags at the tail of the XML (no earlier byte changes)."""
        data = lines.encode()
        self._xml.seek(self._tail)
        self._xml.write(data + CLOSING.encode())
        self._xml.truncate()
        self._xml.flush()
        self._tail += len(data)

    def flush(self) -> None:
        """Put every frame written so far on disk; afterwards both files are consistent."""
        if not self.root or self._bin is None:
            return
        self._bin.flush()  # data first: the XML never points at bytes not yet written
        if self._pending:
            self._write_tail("".join(self._pending))
            self._pending = []

    def close(self) -> None:
        """Flush and close (idempotent)."""
        self.flush()
        for fh in (self._bin, self._xml):
            if fh is not None:
                fh.close()
        self._bin = self._xml = None

    def __enter__(self) -> MembraneSeries:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
