"""Richardson extrapolation and the grid-convergence index of a three-run refinement series.

For values q_1, q_2, q_3 from the finest to the coarsest run at a constant refinement ratio r,
e21 = q_2 - q_1 and e32 = q_3 - q_2; the observed order is p = ln(e32 / e21) / ln r, the
Richardson value q* = q_1 - e21 / (r^p - 1) and the grid-convergence index
GCI = F_s |e21| / (r^p - 1) (Roache's safety factor F_s = 1.25 for three runs).  Only a
monotone series (e32 / e21 > 0) has them; otherwise they are None.
"""

from __future__ import annotations

import math

SAFETY = 1.25


def richardson(q: list[float], r: float, safety: float = SAFETY) -> dict:
    """q from the finest (q[0]) to the coarsest run: e21, e32, their ratio, the observed order,
    the extrapolated value, the GCI of the finest run and whether the series is monotone."""
    e21, e32 = q[1] - q[0], q[2] - q[1]
    out = {"e21": e21, "e32": e32, "ratio": e32 / e21 if e21 else None}
    if not e21 or e32 / e21 <= 0:
        return {**out, "order": None, "extrapolated": None, "gci": None, "monotone": False}
    p = math.log(e32 / e21) / math.log(r)
    den = r ** p - 1
    return {**out, "order": p, "extrapolated": q[0] - e21 / den,
            "gci": safety * abs(e21) / den, "monotone": True}


def gci_at(res: dict, r: float, run: int) -> float | None:
    """The GCI estimate of run ``run`` (0 finest, 1 middle) of a monotone series: the finest
    run's GCI times r^(p run)."""
    if res.get("gci") is None:
        return None
    return res["gci"] * r ** (res["order"] * run)


def combined(primary: dict, others: list[dict], r: float) -> tuple[float | None, float | None]:
    """A reference from three-run series: ``primary``'s extrapolated value, with its GCI (finest
    run) and the GCIs of ``others`` at their middle runs (:func:`gci_at`; the runs the primary
    series' middle run shares) added in quadrature.  A non-monotone other series adds nothing;
    a non-monotone primary gives (None, None)."""
    if primary.get("extrapolated") is None:
        return None, None
    parts = [primary["gci"]] + [gci_at(o, r, 1) or 0.0 for o in others]
    return primary["extrapolated"], math.sqrt(sum(x * x for x in parts))
