"""Peak memory of the shipped cases: each run in a fresh process, its maximum resident set size
(the kernel's ru_maxrss of that process, what ``/usr/bin/time -v`` calls "Maximum resident set
size"), with its set-up time and time per step.

    python benchmarks/memory.py >> benchmarks/results/memory.jsonl
    python benchmarks/memory.py --label before --src /tmp/base_src   # another source tree

One JSON line per case: case, peak_rss_mb, setup_s (the flow operator's assembly and
factorisation, the run summary's ``setup_s``), greens_s (the Green's table of the implicit
coupling, none for other schemes), ms_per_step, steps, wall_s, machine, date.  The §3.1 case
runs 10 steps (``time.end_time_ms=0.05``): its peak is reached in the set-up; the demo runs
to its steady angle (also recorded), which must stay 23.14 deg.  ``--baseline`` adds the
process that only imports fem_rbc.run (python, dolfinx, petsc4py): the floor of every case.
Cases run one after another: the machine's other load shifts the times, not the memory.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "shear_tanktreading": (ROOT / "cases/shear_tanktreading.yaml", ["time.end_time_ms=0.05"]),
    "demo_shear": (ROOT / "cases/demo_shear.yaml", []),
}


def _run(cmd: list[str], env: dict, cwd: Path) -> tuple[int, float]:
    """(exit status, peak RSS in MB) of one child process."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, usage.ru_maxrss / 1024  # kB on Linux


def _machine() -> dict:
    return {"machine": f"{platform.machine()} {os.cpu_count()} cpu",
            "loadavg_1min": os.getloadavg()[0],
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}


def measure(case: str, env: dict, cwd: Path, label: str) -> dict:
    path, overrides = CASES[case]
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "fem_rbc", "run", str(path), "--out", out, "--overwrite"]
        for o in overrides:
            cmd += ["--set", o]
        rc, peak = _run(cmd, env, cwd)
        if rc != 0:
            raise RuntimeError(f"{case}: fem-rbc run exited with {rc}")
        s = json.loads((Path(out) / "summary.json").read_text())
    parts = s.get("time_per_step_parts_s", {})
    greens = parts.get("greens_table_setup")
    return {"benchmark": "memory", "label": label, "case": case, "overrides": overrides,
            "peak_rss_mb": round(peak, 1), "setup_s": round(s["setup_s"], 3),
            "greens_s": None if greens is None else round(greens * s["steps"], 3),
            "ms_per_step": round(1e3 * s["time_per_step_s"], 2), "steps": s["steps"],
            "wall_s": round(s["wall_time_s"], 2), "n_unknowns": s["n_unknowns"],
            "steady_angle_deg": s.get("steady_angle_deg"), **_machine()}


def baseline(env: dict, cwd: Path, label: str) -> dict:
    rc, peak = _run([sys.executable, "-c", "import fem_rbc.run"], env, cwd)
    if rc != 0:
        raise RuntimeError("import fem_rbc.run failed")
    return {"benchmark": "memory", "label": label, "case": "import fem_rbc.run",
            "peak_rss_mb": round(peak, 1), **_machine()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=list(CASES), help=f"of {list(CASES)}")
    ap.add_argument("--label", default="", help="a tag written on every line")
    ap.add_argument("--src", help="run fem_rbc from this source tree (e.g. an older commit's)")
    ap.add_argument("--baseline", action="store_true", help="also the bare import")
    args = ap.parse_args()
    env = dict(os.environ)
    cwd = ROOT  # python -m puts the working directory first on the path: the tree to run
    if args.src:
        cwd = Path(args.src).resolve()
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(cwd), env.get("PYTHONPATH")]))
    if args.baseline:
        print(json.dumps(baseline(env, cwd, args.label)), flush=True)
    for case in args.cases:
        print(json.dumps(measure(case, env, cwd, args.label)), flush=True)


if __name__ == "__main__":
    main()
