"""The pieces of a validation study in ``fem-rbc report``: the runs it needs, what it found,
and the registry the chapters fill.

A :class:`Study` pairs a statement of the dissertation (its section and figure) with a plan of
runs (reduced with ``--quick``) and an analysis that turns the finished runs into a
:class:`Finding`: fem_rbc's numbers, a figure, and a verdict, *reproduced* or *differs* (with
the measured difference and, where it differs, the likely cause).  The verdict's rule is
written in the study before any run (each chapter module's docstrings say it), so a report
cannot be tuned after the fact.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fem_rbc.analysis.plots import read_table
from fem_rbc.io.run_folder import read_summary

VERDICTS = ("reproduced", "differs", "incomplete", "not run")


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: a case file of ``cases/`` with --set overrides.  ``cost_s`` is the
    rough wall time on one core (the longest runs start first); ``params``: the study's own
    parameters of the run (s*, lambda, ...), for its analysis (not part of the run's hash)."""

    name: str
    case: str
    sets: tuple[str, ...] = ()
    cost_s: float = 60.0
    params: dict = field(default_factory=dict, compare=False)


@dataclass
class RunResult:
    """A finished (or stopped) run read back from its folder."""

    spec: RunSpec
    folder: Path
    summary: dict | None

    @property
    def status(self) -> str:
        return (self.summary or {}).get("status", "missing")

    @property
    def params(self) -> dict:
        return self.spec.params

    @property
    def ok(self) -> bool:
        return self.status in ("steady", "finished")

    def cells(self) -> dict[str, np.ndarray]:
        return read_table(self.folder / "cells.csv")

    def angle(self) -> float | None:
        """The steady angle of a run that reached one."""
        return (self.summary or {}).get("steady_angle_deg") if self.status == "steady" else None


@dataclass
class Finding:
    """What a study found: a verdict (one of VERDICTS), the numbers as (quantity, value)
    rows, the measured difference from the statement, the likely cause where it differs, and
    the figure."""

    verdict: str
    numbers: list[tuple[str, str]]
    difference: str
    cause: str = ""
    figure: Path | None = None

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict: {self.verdict!r} is not one of {', '.join(VERDICTS)}")


@dataclass(frozen=True)
class Study:
    """A statement of the dissertation and how fem_rbc checks it."""

    key: str
    section: str
    figure: str
    title: str
    statement: str
    plan: Callable[[bool], list[RunSpec]]
    analyse: Callable[[dict[str, RunResult], Path], Finding]
    quick_note: str = ""  # what --quick leaves out, if anything
    tags: tuple[str, ...] = field(default_factory=tuple)


REGISTRY: dict[str, Study] = {}


def register(study: Study) -> Study:
    """Add a study to the registry (keys are unique)."""
    if study.key in REGISTRY:
        raise ValueError(f"study {study.key!r} is registered twice")
    REGISTRY[study.key] = study
    return study


def missing(results: dict[str, RunResult], names: list[str] | None = None) -> Finding | None:
    """An "incomplete" finding naming the runs that did not finish, or None."""
    bad = [f"{n}: {r.status}" + (f" ({r.summary.get('message', '')[:80]})"
                                 if r.summary and r.summary.get("message") else "")
           for n, r in results.items() if (names is None or n in names) and not r.ok]
    if not bad:
        return None
    return Finding("incomplete", [], "runs did not finish: " + "; ".join(bad))


def read_result(spec: RunSpec, folder: Path) -> RunResult:
    return RunResult(spec, folder, read_summary(folder))


def fmt(x: float | None, unit: str = "", digits: int = 2) -> str:
    """A number for the report ('—' for None)."""
    if x is None:
        return "—"
    return f"{x:.{digits}f}{unit}"


def cell_set(s_star: float, center: tuple[float, float], angle: float = 0.0, **extra) -> str:
    """The --set value of a one-cell ``cells`` list."""
    items = [f"s_star: {s_star}", f"center_um: [{center[0]}, {center[1]}]",
             f"angle_deg: {angle}"] + [f"{k}: {v!r}" for k, v in extra.items()]
    return "cells=[{" + ", ".join(items) + "}]"
