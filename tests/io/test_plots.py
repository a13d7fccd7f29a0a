"""`fem-rbc plot`: the membrane snapshots come from membranes.xdmf (or an old frames.npy)."""

from __future__ import annotations

import numpy as np
import pytest

from fem_rbc.analysis import plots
from fem_rbc.io.membranes import MembraneSeries


@pytest.fixture
def saved(monkeypatch):
    """The figures plot_run saves, by file name."""
    figs = {}

    def keep(fig, path):
        figs[path.name] = fig
        path.write_bytes(b"png")
        return path

    monkeypatch.setattr(plots, "_save", keep)
    return figs


def _rings(fig) -> list[np.ndarray]:
    return [np.asarray(line.get_xydata()) for line in fig.axes[0].lines
            if len(line.get_xdata()) > 1]


def _expected(X: np.ndarray) -> list[np.ndarray]:
    picks = np.unique(np.linspace(0, len(X) - 1, 6).astype(int))  # 6 snapshots spread evenly
    return [np.vstack([cell, cell[:1]]) for i in picks for cell in X[i]]


def _series(n=8, n_cells=2, nodes=10, seed=0):
    rng = np.random.default_rng(seed)
    return np.arange(n) * 0.25, rng.standard_normal((n, n_cells, nodes, 2))


@pytest.mark.parametrize("layout", ["xdmf", "npy"])
def test_shapes_drawn_from_the_stored_frames(tmp_path, saved, layout):
    t, X = _series()
    if layout == "xdmf":
        with MembraneSeries(tmp_path) as s:
            for k in range(len(t)):
                s.write(t[k], X[k])
    else:  # a folder from before membranes.bin
        np.save(tmp_path / "frames.npy", X)
        np.save(tmp_path / "frames_t.npy", t)
    out = plots.plot_run(tmp_path)
    assert [p.name for p in out] == ["shapes.png"]
    got, want = _rings(saved["shapes.png"]), _expected(X)
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert np.array_equal(g, w)


def test_no_frames_no_shapes(tmp_path, saved):
    assert plots.plot_run(tmp_path) == [] and not saved
