"""Couplings of bodies and flow (§2.5.3), picked by name (``ib.scheme``) from a registry.

A coupling orders one step: how the markers move (eqs. 2.24-2.25) and which forcing (eqs. 2.12,
2.21) the flow model gets.  Each declares the flow traits it requires
(:class:`fem_rbc.coupling.base.Requirements`); :func:`check_compatible` turns an unsupported
combination into a one-line configuration error before anything is built or written.
"""

from __future__ import annotations

from fem_rbc.config import ConfigError
from fem_rbc.coupling.explicit import ExplicitEuler, FlowOnly, Midpoint
from fem_rbc.coupling.implicit import GreensImplicit
from fem_rbc.flow.model import MODEL_TRAITS

COUPLINGS = {c.name: c for c in (ExplicitEuler, Midpoint, GreensImplicit, FlowOnly)}


def check_compatible(scheme: str, model: str) -> None:
    """Raise ConfigError if coupling `scheme` cannot run on flow model `model`."""
    unmet = COUPLINGS[scheme].requires.unmet(MODEL_TRAITS[model])
    if unmet:
        ok = [m for m, t in MODEL_TRAITS.items() if not COUPLINGS[scheme].requires.unmet(t)]
        raise ConfigError(f"ib.scheme: {scheme} needs a {' and '.join(unmet)} flow, which "
                          f"flow.model: {model} is not; expected flow.model one of "
                          f"{', '.join(ok)}, or ib.scheme euler")


__all__ = ["COUPLINGS", "ExplicitEuler", "FlowOnly", "GreensImplicit", "Midpoint",
           "check_compatible"]
