"""Running the report's studies: every run is named by the hash of its resolved configuration,
so a run two studies share (the demo cell is the λ = 1 point of §5.1 and a point of §3.1) runs
once, and a report run again reuses every run whose configuration has not changed.

Runs go through the engine of ``fem-rbc sweep`` (fem_rbc.sweep): ``jobs`` at a time, each its
own ``fem-rbc run`` process, finished ones skipped, interrupted ones resumed, unstable ones
kept as results (a study may expect a run to fail: §5.3's step limit).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import fem_rbc
from fem_rbc import config as cfgmod
from fem_rbc.config import ConfigError
from fem_rbc.report.study import RunResult, RunSpec, Study, read_result
from fem_rbc.sweep import Sweep, SweepCase, run_sweep
from fem_rbc.sweep import plan as plan_of

CASES = Path(fem_rbc.__file__).resolve().parent.parent / "cases"


def case_path(spec: RunSpec) -> Path:
    path = CASES / spec.case
    if not path.is_file():
        raise ConfigError(f"{spec.case}: no such case file in {CASES} (fem-rbc report needs the "
                          "repository's cases/ folder)")
    return path


def config_hash(spec: RunSpec) -> str:
    """12 hex digits of the SHA-256 of the run's resolved configuration (every key, defaults
    included: the same physics and numerics give the same hash, whatever the --set spelling).
    A new option of fem_rbc changes every hash: a report after an upgrade runs again rather
    than reuse a run made under other defaults."""
    cfg = cfgmod.load(case_path(spec), list(spec.sets))
    text = json.dumps(cfgmod.to_dict(cfg), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def plan_runs(studies: list[Study], quick: bool) -> dict[str, dict[str, tuple[RunSpec, str]]]:
    """{study key: {run name: (spec, hash)}}; a bad configuration is a ConfigError naming the
    study and the run."""
    out = {}
    for st in studies:
        runs = {}
        for spec in st.plan(quick):
            try:
                runs[spec.name] = (spec, config_hash(spec))
            except ConfigError as exc:
                raise ConfigError(f"study {st.key}, run {spec.name}: {exc}") from None
        out[st.key] = runs
    return out


def sweep_of(plan: dict[str, dict[str, tuple[RunSpec, str]]], runs_dir: Path) -> Sweep:
    """One sweep of the distinct runs of every study, the longest first."""
    unique: dict[str, RunSpec] = {}
    users: dict[str, list[str]] = {}
    for key, runs in plan.items():
        for name, (spec, h) in runs.items():
            unique.setdefault(h, spec)
            users.setdefault(h, []).append(f"{key}/{name}")
    order = sorted(unique, key=lambda h: -unique[h].cost_s)
    cases = tuple(SweepCase(h, unique[h].sets, {"runs": " ".join(users[h])},
                            base=case_path(unique[h])) for h in order)
    first = cases[0].base if cases else CASES / "demo_shear.yaml"
    return Sweep(first, runs_dir, cases)


def reusable(sweep: Sweep) -> int:
    """How many of the sweep's runs are already done (the sweep engine will skip them)."""
    return sum(plan_of(c, sweep) is None for c in sweep.cases)


def run_all(sweep: Sweep, jobs: int, stream=None) -> None:
    """Run what is not yet done (one progress line per run)."""
    if sweep.cases:
        run_sweep(sweep, jobs, stream=stream)


def results_of(runs: dict[str, tuple[RunSpec, str]], runs_dir: Path) -> dict[str, RunResult]:
    return {name: read_result(spec, runs_dir / h) for name, (spec, h) in runs.items()}
