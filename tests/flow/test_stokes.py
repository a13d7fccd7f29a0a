"""Stokes solvers against exact solutions (REFERENCE.md): Poiseuille, Couette, manufactured
periodic solution (convergence orders), periodicity and the non-stationary start-up series."""

from __future__ import annotations

import numpy as np
import pytest
import ufl

from fem_rbc.analysis import theory
from fem_rbc.flow.evaluate import evaluate_function
from fem_rbc.flow.fields import assemble_load, integrate, to_function
from fem_rbc.flow.stokes import StokesParams, StokesSolver
from tests.conftest import cached_spaces

ELEMENTS = ["taylor_hood", "p1_iso_p2"]
MU = 1.2


@pytest.mark.parametrize("element", ELEMENTS)
def test_poiseuille_exact(element):
    """Both elements hold the parabola at the nodes: TH contains it exactly, P1-iso-P2 is
    nodally exact (1D P1 Galerkin is nodally exact for a constant load)."""
    sp_ = cached_spaces(20.0, 10.0, 32, element)
    u_max = 0.018
    fx = theory.poiseuille_force_for_umax(u_max, 10.0, MU)
    u, p = StokesSolver(sp_, StokesParams(mu=MU, body_force=(fx, 0.0))).solve()
    y = sp_.u_nodes[:, 1]
    exact = theory.poiseuille_u(y, fx, 10.0, MU)
    # round-off of a ~1e5-unknown LU solve: eps * cond(S) ~ 1e-12 relative
    assert np.abs(u[0::2] - exact).max() < 1e-11 * u_max
    assert np.abs(u[1::2]).max() < 1e-11 * u_max
    assert np.abs(p).max() < 1e-10  # no pressure gradient: the body force drives the flow


@pytest.mark.parametrize("element", ELEMENTS)
def test_couette_exact(element):
    sp_ = cached_spaces(20.0, 10.0, 32, element)
    U = 0.0035
    u, _ = StokesSolver(sp_, StokesParams(mu=MU, u_bottom=-U, u_top=U)).solve()
    exact = theory.couette_u(sp_.u_nodes[:, 1], U, 10.0)
    assert np.abs(u[0::2] - exact).max() < 1e-11 * U
    assert np.abs(u[1::2]).max() < 1e-11 * U


def _manufactured_errors(element, ppu, L=10.0, H=5.0, mu=1.3):
    sp_ = cached_spaces(L, H, ppu, element)
    x = ufl.SpatialCoordinate(sp_.mesh)
    k = 2 * np.pi / L
    ue = ufl.as_vector([np.pi / H * ufl.sin(2 * np.pi * x[1] / H) * ufl.cos(k * x[0]),
                        k * ufl.sin(np.pi * x[1] / H) ** 2 * ufl.sin(k * x[0])])
    pe = ufl.cos(k * x[0]) * ufl.cos(np.pi * x[1] / H)
    f = -mu * ufl.div(ufl.grad(ue)) + ufl.grad(pe)
    b = assemble_load(ufl.inner(f, ufl.TestFunction(sp_.V)) * ufl.dx, sp_.V)
    u, p = StokesSolver(sp_, StokesParams(mu=mu)).solve(b)
    uh, ph = to_function(u, sp_.V), to_function(p, sp_.Q)
    eu = np.sqrt(integrate(ufl.inner(uh - ue, uh - ue), sp_.mesh))
    ep = np.sqrt(integrate((ph - pe) ** 2, sp_.mesh))
    return eu, ep, sp_, uh


# measured (2026-12-12): TH u 2.997, 2.994; p 2.14, 2.04 — iso u 1.97, 1.99; p 1.95, 1.81
EXPECTED_ORDER = {"taylor_hood": (3.0, 2.0), "p1_iso_p2": (2.0, 1.0)}


@pytest.mark.parametrize("element", ELEMENTS)
def test_manufactured_convergence(element):
    errs = np.array([_manufactured_errors(element, n)[:2] for n in (16, 32, 64)])
    rates = np.log2(errs[:-1] / errs[1:])
    ou, op = EXPECTED_ORDER[element]
    # velocity: within 0.15 of the theoretical order on the two finest pairs
    assert np.all(np.abs(rates[:, 0] - ou) < 0.15), rates
    # pressure: at least the theoretical order (P1-iso-P2: 1, often ~1.5-2 on uniform meshes)
    assert np.all(rates[:, 1] > op - 0.15), rates
    if element == "taylor_hood":
        assert np.all(rates[:, 1] < op + 0.3), rates


def test_periodicity_x_dependent_forcing():
    """u(0, y) = u(L, y) for the FE function, under forcing that depends on x."""
    eu, _, sp_, uh = _manufactured_errors("taylor_hood", 32)
    ys = np.linspace(0.1, 4.9, 7)
    left = evaluate_function(uh, np.c_[np.zeros_like(ys), ys])
    right = evaluate_function(uh, np.c_[np.full_like(ys, 10.0), ys])
    # the dof values are identical; evaluation at x = 0 and x = L differs by the round-off of
    # the reference-cell pull-back (~1e-11 relative)
    assert np.abs(left - right).max() < 1e-10 * np.abs(left).max()
    assert np.abs(left).max() > 0.1  # the field is not trivially zero there


@pytest.mark.parametrize("element", ELEMENTS)
def test_startup_poiseuille_first_order_in_time(element):
    """Backward-Euler start-up from rest against the Fourier series; error O(dt)."""
    H, fx, rho = 10.0, 0.001, 1.0
    sp_ = cached_spaces(5.0, H, 32, element)
    y = sp_.u_nodes[:, 1]
    T = 4.0
    errs = []
    for n_steps in (20, 40):
        dt = T / n_steps
        s = StokesSolver(sp_, StokesParams(mu=MU, rho=rho, alpha=1, dt=dt, body_force=(fx, 0)))
        u = np.zeros(sp_.n_u)
        for _ in range(n_steps):
            u, _ = s.solve(None, u)
        exact = theory.poiseuille_startup_u(y, T, fx, H, MU, rho)
        errs.append(np.abs(u[0::2] - exact).max() / np.abs(exact).max())
    assert errs[1] < 0.05  # within 5 % at T ~ 0.5 viscous times with 40 steps
    assert 1.7 < errs[0] / errs[1] < 2.3, errs  # first order in dt
