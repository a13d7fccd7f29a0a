"""The render frames the channel: the flow field fills most of the picture whatever the
channel's aspect ratio (the colour bar beside it), instead of a small box in a white window."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = str(Path(__file__).resolve().parents[2])


@pytest.mark.parametrize("length,height", [(28.0, 14.0), (100.0, 10.0)])
def test_render_fills_the_picture(tmp_path, length, height):
    import matplotlib.image

    h = 0.5
    nx, ny1 = int(length / h), int(height / h) + 1
    y = np.arange(ny1) * h
    u = np.zeros((ny1, nx, 2))
    u[:, :, 0] = (y / height - 0.5)[:, None] * 1e-3  # shear flow
    np.savez(tmp_path / "fluid_lattice.npz", u=u, h=h)
    # in a fresh process, as `fem-rbc plot` runs it: an offscreen GL context opened inside the
    # test process after the FE tests can abort it
    subprocess.run([sys.executable, "-c", "import sys; from pathlib import Path; "
                    "from fem_rbc.analysis import plots; plots.render(Path(sys.argv[1]))",
                    str(tmp_path)], check=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": ROOT})
    img = matplotlib.image.imread(tmp_path / "render.png")
    background = np.all(img[..., :3] > 0.97, axis=-1)
    # the channel takes 82 % of the width: measured 0.64 (28 x 14) and 0.46 (100 x 10, whose
    # window is clamped at 200 px high); the earlier fixed 1400 x 500 window: 0.25 and 0.08
    assert 1.0 - background.mean() > (0.6 if length / height < 3 else 0.4)
