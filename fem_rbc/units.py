"""The one unit system of fem_rbc, and the dimensionless groups of the dissertation.

Code units
----------
length micrometre (um), time microsecond (us), mass picogram (pg). Derived units:

=====================  ==============================  ====================================
quantity               code unit                       SI value
=====================  ==============================  ====================================
velocity               um/us                           1 m/s   (1.8 cm/s -> 0.018)
shear rate             1/us                            1e6 1/s (500 1/s -> 5e-4)
density                pg/um^3                         1000 kg/m^3 (plasma: 1.0)
dynamic viscosity      pg/(um us)                      1e-3 Pa s (plasma 1.2e-3 Pa s: 1.2)
force                  pg um/us^2                      1e-9 N
energy                 pg um^2/us^2                    1e-15 J
pressure / stress      pg/(um us^2)                    1e3 Pa
2D energy per depth    = force unit                    1e-9 J/m = 1e-9 N
2D nodal force         pg/us^2 (force per depth)       1e-3 N/m
2D body force density  pg/(um^2 us^2)                  1e9 N/m^3
=====================  ==============================  ====================================

In 2D every extensive quantity is per unit depth: the membrane energy ``E_l + E_b + Gamma_s``
(eqs. 2.9-2.11) is an energy per depth [J/m = N], the nodal force of eq. (2.12) ``F = -dE/dr`` is a
force per depth [N/m] and spreading it with the 2D delta of eq. (2.23) [1/m^2] gives the body force
``f_B`` of eq. (2.1) in [N/m^3], consistent with ``rho du/dt`` [kg/m^3 * m/s^2].

The dissertation's membrane constants
-------------------------------------
§3.1, §3.2 and §4 give ``k_b = 5e-10``, ``k_l = 5e-8``, ``k_s = 1e-5`` labelled "N m". That label
cannot be right for a 2D model (the energies of eqs. 2.9-2.11 are per unit depth); the numbers
only reproduce the text's own capillary numbers when read as SI numbers of an energy per depth,
i.e. newtons (J/m). In code units (force unit 1e-9 N) this is
``k_b = 0.5``, ``k_l = 50``, ``k_s = 1e4`` (:func:`dissertation_membrane_constants`).

Capillary number ``Ca = mu G R0^3 / B`` (§3.1) needs the bending modulus ``B`` of the discrete
energy (2.10): for small angles ``tan^2(theta/2) ~ theta^2/4`` and ``theta ~ kappa l0``, so
``E_b ~ sum k_b theta^2 / 8 = int (k_b l0 / 4)/2 kappa^2 ds``, i.e. ``B = k_b l0 / 4``
(:func:`bending_modulus`). With ``R0 = 2.8 um``, ``N = 76``, ``l0 = 2 R0 sin(pi/76) = 0.231420 um``:
``B = 0.0289275`` (code units, 1 k_b; Ca = 0.4553 in shear, 6.5566 in Poiseuille).

How the dissertation's cases map onto the groups (``Re = rho U H / mu``; for Poiseuille the text
defines ``U = u_max`` but its numbers use the MEAN velocity ``2/3 u_max``; ``G`` = shear rate, for
Poiseuille the wall shear rate ``4 u_max / H``):

====================  ================  ===============  ======================  ==============
case                  drive             quoted           formula (this module)   reproduced?
====================  ================  ===============  ======================  ==============
§3.1 shear, 1 k_b     500/s, H=7, 14    Ca = 0.455       Ca = 0.455              yes
                                        R0/w = 0.8, 0.4  R0/w = 0.8, 0.4         yes
                                        (Re not given)   Re(U = G H) = 0.0204,
                                                         0.0817
§3.2 Poiseuille 1 k_b u_max 1.8 cm/s    Re = 0.1         Re = 0.100 (mean U)     yes (mean U)
                      H = 10            Ca = 6.55        Ca = 6.55               yes (text)
  Figs 3.5-3.10 1 k_b u_max 1.8, 9.0    Ca 0.065, 0.327  Ca 6.55, 32.8           no: 1/100
  Figs 3.5-3.10 .1k_b u_max 1.8, 9.0    Ca 0.65, 3.27    Ca 65.5, 328            no: 1/100
§3.2 higher Re        u_max 9.0 cm/s    Re = 0.5         Re = 0.500 (mean U)     yes (mean U)
                      u_max 18,36,54    Re = 1, 2, 3     Re = 1, 2, 3 (mean U)   yes (mean U)
§3.3 100 k_b          u_max 18,36,54    Ca 0.65,0.33,    Ca 0.655, 1.31, 1.97    first only
                                        0.22
§4.4 iRBC + RBCs      u_max 2 cm/s      Re = 0.11        Re = 0.111 (mean U)     yes (mean U)
====================  ================  ===============  ======================  ==============

Inconsistencies of the source, as found: (1) the unit "N m" of the membrane constants (they are
N = J/m); (2) the figure captions of Figs 3.5-3.10 quote Ca 100 times smaller than the text's own
Ca = 6.55 for the same case (1 k_b, 1.8 cm/s): a caption value is what one gets with B in other
units (e.g. ``k_b`` taken per cm instead of per m); (3) Re is defined with ``u_max`` but evaluated
with the mean velocity; (4) in §3.3 the quoted Ca falls as 1/Re (0.65, 0.33, 0.22) although
``u_max`` rises with Re, so only the first value follows from the formula (the others would be
obtained by lowering the viscosity instead of raising ``u_max``).
"""

from __future__ import annotations

from typing import NamedTuple, Union

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "UM",
    "US",
    "PG",
    "QUANTITIES",
    "si_factor",
    "cgs_factor",
    "from_si",
    "to_si",
    "from_cgs",
    "to_cgs",
    "PLASMA_DENSITY",
    "PLASMA_VISCOSITY",
    "R0_DISSERTATION",
    "N_DISSERTATION",
    "MembraneConstants",
    "dissertation_membrane_constants",
    "dissertation_cases",
    "bending_modulus",
    "stretch_modulus",
    "continuum_multiples",
    "reynolds",
    "capillary",
    "confinement",
    "swelling_ratio",
    "couette_shear_rate",
    "couette_wall_speed",
    "poiseuille_wall_shear_rate",
    "poiseuille_mean_velocity",
    "poiseuille_body_force",
]

Value = Union[float, NDArray[np.float64]]

#: the base units in SI: 1 code length = 1e-6 m, 1 code time = 1e-6 s, 1 code mass = 1e-15 kg
UM = 1.0e-6
US = 1.0e-6
PG = 1.0e-15

#: (mass, length, time) exponents of named quantities
QUANTITIES: dict[str, tuple[int, int, int]] = {
    "length": (0, 1, 0),
    "time": (0, 0, 1),
    "mass": (1, 0, 0),
    "area": (0, 2, 0),
    "velocity": (0, 1, -1),
    "acceleration": (0, 1, -2),
    "shear_rate": (0, 0, -1),
    "density": (1, -3, 0),
    "viscosity": (1, -1, -1),
    "kinematic_viscosity": (0, 2, -1),
    "force": (1, 1, -2),
    "energy": (1, 2, -2),
    "pressure": (1, -1, -2),
    "energy_per_length": (1, 1, -2),  # 2D energies (eqs. 2.9-2.11), = force
    "force_per_length": (1, 0, -2),  # 2D nodal force (eq. 2.12)
    "force_density": (1, -2, -2),  # body force per volume f of eq. (2.1)
}


def _dims(quantity: str | tuple[int, int, int]) -> tuple[int, int, int]:
    if isinstance(quantity, tuple):
        return quantity
    try:
        return QUANTITIES[quantity]
    except KeyError:
        raise ValueError(f"unknown quantity {quantity!r}; known: {sorted(QUANTITIES)}") from None


def si_factor(quantity: str | tuple[int, int, int]) -> float:
    """SI value of one code unit of ``quantity`` (a name of :data:`QUANTITIES` or exponents
    ``(mass, length, time)``); e.g. ``si_factor("force") == 1e-9`` (newtons)."""
    m, l, t = _dims(quantity)
    return PG**m * UM**l * US**t


def cgs_factor(quantity: str | tuple[int, int, int]) -> float:
    """cgs value (g, cm, s) of one code unit of ``quantity``."""
    m, l, t = _dims(quantity)
    return (PG * 1e3) ** m * (UM * 1e2) ** l * US**t


def from_si(value: Value, quantity: str | tuple[int, int, int]) -> Value:
    """Convert an SI value to code units."""
    return value / si_factor(quantity)


def to_si(value: Value, quantity: str | tuple[int, int, int]) -> Value:
    """Convert a code-unit value to SI."""
    return value * si_factor(quantity)


def from_cgs(value: Value, quantity: str | tuple[int, int, int]) -> Value:
    """Convert a cgs value to code units (e.g. 0.012 g/(cm s) -> 1.2)."""
    return value / cgs_factor(quantity)


def to_cgs(value: Value, quantity: str | tuple[int, int, int]) -> Value:
    """Convert a code-unit value to cgs."""
    return value * cgs_factor(quantity)


#: plasma of §3.1: rho = 1.00 g/cm^3, mu = 0.012 g/(cm s), in code units
PLASMA_DENSITY = 1.0
PLASMA_VISCOSITY = 1.2
#: the cell of §2.2: R0 = 2.8 um, N = 76 particles
R0_DISSERTATION = 2.8
N_DISSERTATION = 76


class MembraneConstants(NamedTuple):
    """Spring constants of eqs. (2.9)-(2.11) in code units (force unit 1e-9 N)."""

    k_l: float
    k_b: float
    k_s: float


def dissertation_membrane_constants(k_b_multiple: float = 1.0) -> MembraneConstants:
    """The dissertation's ``k_l = 5e-8, k_b = 5e-10, k_s = 1e-5`` (read as N = J/m, see the module
    docstring) in code units: ``(50, 0.5, 1e4)``. ``k_b_multiple`` scales ``k_b`` only, as in the
    text's "0.1 k_b", "10 k_b", "100 k_b" cases."""
    # 5e-8 N / 1e-9 N = 50 etc., written out exactly (from_si gives them to round-off)
    return MembraneConstants(k_l=50.0, k_b=0.5 * k_b_multiple, k_s=1.0e4)


def bending_modulus(k_b: Value, l0: Value) -> Value:
    """Continuum bending modulus ``B = k_b l0 / 4`` of the discrete energy (2.10)."""
    return k_b * l0 / 4.0


def stretch_modulus(k_l: Value, l0: Value) -> Value:
    """Continuum stretch modulus ``k_l / l0`` of the discrete energy (2.9): a uniform strain
    ``eps`` costs ``k_l eps^2 / 2`` per spring, ``(k_l / l0) eps^2 / 2`` per unit length."""
    return k_l / l0


def continuum_multiples(n_nodes: int, n_ref: int = N_DISSERTATION) -> tuple[float, float]:
    """``(k_b_multiple, k_l_multiple)`` that keep a ring of ``n_nodes`` at the continuum moduli
    of one with ``n_ref`` nodes (same radius ``r0``): the bending modulus ``B = k_b l0 / 4``
    (:func:`bending_modulus`, hence Ca) and the stretch modulus ``k_l / l0``
    (:func:`stretch_modulus`), eqs. (2.9)-(2.10), with ``l0 = 2 r0 sin(pi / N)``.

    Exactly ``(l0_ref / l0, l0 / l0_ref)``, i.e. about ``(N / n_ref, n_ref / N)`` (within 0.07 %
    for ``N = 38``, ``n_ref = 76``). ``k_s`` needs no
    multiple: the area penalty (2.11) does not depend on ``N``.
    """
    ratio = float(np.sin(np.pi / n_ref) / np.sin(np.pi / n_nodes))  # l0_ref / l0, r0 cancels
    return ratio, 1.0 / ratio


def reynolds(rho: Value, U: Value, H: Value, mu: Value) -> Value:
    """``Re = rho U H / mu`` (§3.1, §3.2)."""
    return rho * U * H / mu


def capillary(mu: Value, G: Value, r0: Value, B: Value) -> Value:
    """``Ca = mu G R0^3 / B`` (§3.1) with ``G`` the (wall) shear rate and ``B`` the bending
    modulus (:func:`bending_modulus`)."""
    return mu * G * r0**3 / B


def confinement(r0: Value, w: Value) -> Value:
    """Degree of confinement ``R0 / w`` with ``w`` the channel HALF height (§3.1)."""
    return r0 / w


def swelling_ratio(s_e: Value, r0: Value) -> Value:
    """``s* = s_e / (pi R0^2)`` (end of §2.2)."""
    return s_e / (np.pi * r0**2)


def couette_shear_rate(wall_speed: Value, H: Value) -> Value:
    """Shear rate of the Couette flow of §3.1, walls at ``y = 0, H`` moving at ``-+U_w``:
    ``G = 2 U_w / H``."""
    return 2.0 * wall_speed / H


def couette_wall_speed(shear_rate: Value, H: Value) -> Value:
    """Wall speed ``U_w = G H / 2`` that gives shear rate ``G`` (inverse of the above)."""
    return 0.5 * shear_rate * H


def poiseuille_wall_shear_rate(u_max: Value, H: Value) -> Value:
    """Wall shear rate of plane Poiseuille flow, ``4 u_max / H`` (the ``G_r`` of §3.2)."""
    return 4.0 * u_max / H


def poiseuille_mean_velocity(u_max: Value) -> Value:
    """Mean velocity of plane Poiseuille flow, ``2/3 u_max``."""
    return 2.0 * u_max / 3.0


def poiseuille_body_force(u_max: Value, H: Value, mu: Value) -> Value:
    """Body force ``f_x = 8 mu u_max / H^2`` that drives plane Poiseuille flow (the ``f_p`` of
    eq. 2.1)."""
    return 8.0 * mu * u_max / H**2


def dissertation_cases() -> list[dict[str, object]]:
    """The dissertation's flow cases with their quoted and recomputed Re and Ca (code units).

    Each entry: ``case``, ``drive``, ``k_b_multiple``, ``H`` (um), ``shear_rate`` (1/us),
    ``Re`` (recomputed; Poiseuille with the mean velocity), ``Ca`` (recomputed), ``Re_quoted``,
    ``Ca_quoted`` (``None`` where the text gives none). See the module docstring's table.
    """
    B1 = bending_modulus(0.5, 2.0 * R0_DISSERTATION * np.sin(np.pi / N_DISSERTATION))
    rho, mu, r0 = PLASMA_DENSITY, PLASMA_VISCOSITY, R0_DISSERTATION
    out: list[dict[str, object]] = []

    def add(case: str, drive: str, kbm: float, H: float, G: float, U: float,
            re_q: float | None, ca_q: float | None) -> None:
        out.append({"case": case, "drive": drive, "k_b_multiple": kbm, "H": H, "shear_rate": G,
                    "Re": reynolds(rho, U, H, mu), "Ca": capillary(mu, G, r0, kbm * B1),
                    "Re_quoted": re_q, "Ca_quoted": ca_q})

    G = from_si(500.0, "shear_rate")
    for H in (7.0, 14.0):
        add("3.1 shear", f"Couette G=500/s H={H:g}", 1.0, H, G, G * H, None, 0.455)
    cases_32 = [
        ("3.2 text", 1.0, 1.8, 0.1, 6.55),
        ("3.2 Figs 3.6/3.8", 1.0, 1.8, 0.1, 0.065),
        ("3.2 Figs 3.6/3.8", 1.0, 9.0, 0.5, 0.327),
        ("3.2 Figs 3.5/3.7", 0.1, 1.8, 0.1, 0.65),
        ("3.2 Figs 3.5/3.7", 0.1, 9.0, 0.5, 3.27),
        ("3.2 higher Re", 1.0, 18.0, 1.0, None),
        ("3.2 higher Re", 1.0, 36.0, 2.0, None),
        ("3.2 higher Re", 1.0, 54.0, 3.0, None),
        ("3.3 stiff", 100.0, 18.0, 1.0, 0.65),
        ("3.3 stiff", 100.0, 36.0, 2.0, 0.33),
        ("3.3 stiff", 100.0, 54.0, 3.0, 0.22),
        ("4.4 iRBC+RBCs", 1.0, 2.0, 0.11, None),
    ]
    for case, kbm, umax_cms, re_q, ca_q in cases_32:
        u_max = from_cgs(umax_cms, "velocity")
        add(case, f"Poiseuille u_max={umax_cms:g} cm/s H=10", kbm, 10.0,
            poiseuille_wall_shear_rate(u_max, 10.0), poiseuille_mean_velocity(u_max), re_q, ca_q)
    return out
