"""The Richardson extrapolation and grid-convergence index of postprocess/converged_angle.py on
sequences with a known limit and order."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "postprocess"))
import converged_angle as ca  # noqa: E402


@pytest.mark.parametrize("p", [0.8, 1.0, 2.0])
def test_richardson_recovers_limit_and_order(p):
    """theta(h) = 22 + 3 h^p on h = 1, 1.5, 2.25: the order and the limit exactly, and the
    GCI is 1.25 times the true error of the finest run."""
    theta = [22.0 + 3.0 * (1.5 ** k) ** p for k in range(3)]
    r = ca.richardson(theta)
    assert r["monotone"] and r["order"] == pytest.approx(p, rel=1e-12)
    assert r["extrapolated_deg"] == pytest.approx(22.0, abs=1e-12)
    assert r["gci_deg"] == pytest.approx(1.25 * 3.0, rel=1e-12)


def test_oscillating_sequence_has_no_extrapolation():
    r = ca.richardson([22.0, 22.3, 22.1])
    assert not r["monotone"] and r["extrapolated_deg"] is None and r["gci_deg"] is None
