"""``fem-rbc sweep --jobs 2`` against ``--jobs 1`` on a 4-case demo-size sweep.

The sweep is cases/demo_shear.yaml at s* = 0.6, 0.7, 0.8, 0.9 (the shape is set through the
cells list), each run to 10 ms (about 2 000 steps, 10-20 s).  Both sweeps run into fresh temporary
folders, one after the other, as a user would start them (``fem-rbc sweep`` in a subprocess:
the process start-up and the per-case processes are part of the figure).  One JSON line: the
wall time of each and their ratio.

    python benchmarks/sweep.py >> benchmarks/results/sweep.jsonl
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from particles import meta  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = [{"name": f"s{s:.1f}", "set": [f"cells=[{{s_star: {s}, center_um: [14.0, 7.0], "
                                     f"angle_deg: 30.0}}]"]} for s in (0.6, 0.7, 0.8, 0.9)]


def sweep_file(folder: Path) -> Path:
    path = folder / "sweep.yaml"
    path.write_text(json.dumps({"base": str(ROOT / "cases" / "demo_shear.yaml"),
                                "out": str(folder / "out"),
                                "set": ["time.end_time_ms=10.0", "output.fields=false"],
                                "cases": CASES, "columns": ["final_angle_deg"]}))
    return path


def timed(jobs: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        path = sweep_file(Path(tmp))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "fem_rbc", "sweep", str(path), "--jobs",
                        str(jobs)], check=True, capture_output=True)
        wall = time.perf_counter() - t0
        with open(Path(tmp) / "out" / "sweep.csv") as f:
            status = [r["status"] for r in csv.DictReader(f)]
    if len(status) != len(CASES) or set(status) - {"finished", "steady"}:
        raise RuntimeError(f"the sweep did not finish every case: {status}")
    return wall


def main() -> None:
    m = meta()
    one = timed(1)
    two = timed(2)
    print(json.dumps({**m, "bench": "sweep", "cases": len(CASES), "jobs1_s": one,
                      "jobs2_s": two, "speedup": one / two}), flush=True)


if __name__ == "__main__":
    main()
