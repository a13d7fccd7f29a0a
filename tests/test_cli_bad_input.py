"""Bad input: every case in tests/bad_cases/ must fail fast with exit code 2 and one line.

The contract (fem_rbc.cli): a bad case file gives exit code 2 and exactly one line on stderr,
"fem-rbc: error: <message naming the key>", no traceback, and nothing written (the results folder
is not created).  Each corpus file states on its first line, "# expect: <substring>", what the
message must contain; tests/bad_cases/README.md lists them.  A second line "# xfail: <reason>"
marks a known bug (a case that is not rejected yet): strict xfail, so that fixing it shows.

The whole corpus runs in-process through fem_rbc.cli.main (fast, and with the mesh builder
patched to fail, which proves that the error comes before any mesh); a handful of cases also run
as real subprocesses to prove the exit code and the no-traceback contract end to end.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fem_rbc.cli import EXIT_BAD_INPUT, main

ROOT = Path(__file__).resolve().parent.parent
BAD = Path(__file__).resolve().parent / "bad_cases"
CORPUS = sorted(BAD.glob("*.yaml"))
# files that cannot carry the "# expect:" line
NO_HEADER = {"empty.yaml": "the case file is empty"}
PREFIX = "fem-rbc: error: "
SLOW_S = 10.0  # a bad case that takes longer than this to be rejected is a bug


def _header(path: Path) -> tuple[str, str | None]:
    """(expected substring, xfail reason or None) from the first two lines of a corpus file."""
    if path.name in NO_HEADER:
        return NO_HEADER[path.name], None
    lines = path.read_bytes().decode("utf-8", "replace").splitlines()
    assert lines and lines[0].startswith("# expect: "), f"{path.name}: no '# expect:' first line"
    xfail = lines[1][len("# xfail: "):] if len(lines) > 1 and lines[1].startswith("# xfail: ") \
        else None
    return lines[0][len("# expect: "):].strip(), xfail


def _params(paths):
    out = []
    for p in paths:
        expect, xfail = _header(p)
        marks = [pytest.mark.xfail(strict=True, reason=xfail)] if xfail else []
        out.append(pytest.param(p, expect, id=p.stem, marks=marks))
    return out


def _check_message(err: str, expect: str) -> None:
    assert err.endswith("\n") and err.count("\n") == 1, f"not exactly one line: {err!r}"
    assert err.startswith(PREFIX), err
    assert "Traceback" not in err, err
    assert expect in err, f"expected {expect!r} in {err!r}"


@pytest.fixture
def no_mesh(monkeypatch):
    """Make building a mesh fail loudly: a bad case must be rejected before that point."""
    import fem_rbc.run

    def boom(*args, **kwargs):
        raise AssertionError("a mesh was built for a bad case")

    monkeypatch.setattr(fem_rbc.run, "build_flow_model", boom)


@pytest.fixture
def no_output(monkeypatch):
    """Make opening the results folder fail loudly: a bad case must be rejected before that."""
    import fem_rbc.run

    def boom(*args, **kwargs):
        raise AssertionError("the results folder was opened for a bad case")

    monkeypatch.setattr(fem_rbc.run, "RunFolder", boom)


def test_corpus_size_and_headers():
    assert len(CORPUS) >= 28
    for p in CORPUS:
        _header(p)  # every file states what it expects
    listed = (BAD / "README.md").read_text()
    missing = [p.name for p in CORPUS if p.name not in listed]
    assert not missing, f"not listed in tests/bad_cases/README.md: {missing}"


# --- the whole corpus, in-process ------------------------------------------------------------

@pytest.mark.parametrize("case, expect", _params(CORPUS))
def test_run_rejects(case, expect, tmp_path, capsys, no_mesh, no_output):
    out = tmp_path / "out"
    rc = main(["run", str(case), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == EXIT_BAD_INPUT, cap.err
    _check_message(cap.err, expect)
    assert cap.out == ""
    assert not out.exists(), "the results folder was created for a bad case"


@pytest.mark.slow  # a wall-clock assert: not in the default suite
def test_bad_cases_rejected_quickly(tmp_path, capsys):
    for case in CORPUS:
        t0 = time.perf_counter()
        main(["run", str(case), "--out", str(tmp_path / case.stem)])
        elapsed = time.perf_counter() - t0
        capsys.readouterr()
        assert elapsed < SLOW_S, f"{case.name} took {elapsed:.1f} s to be rejected"


@pytest.mark.parametrize("case, expect", _params(CORPUS))
def test_info_rejects(case, expect, capsys, no_mesh):
    rc = main(["info", str(case)])
    cap = capsys.readouterr()
    assert rc == EXIT_BAD_INPUT, cap.err
    _check_message(cap.err, expect)
    assert cap.out == ""


def test_missing_case_file(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["run", str(tmp_path / "no_such_case.yaml"), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == EXIT_BAD_INPUT
    _check_message(cap.err, "no_such_case.yaml: case file not found")
    assert not out.exists()


def test_directory_as_case_file(tmp_path, capsys):
    rc = main(["info", str(tmp_path)])
    assert rc == EXIT_BAD_INPUT
    _check_message(capsys.readouterr().err, "case file not found")


@pytest.mark.parametrize("case, item, expect", [
    ("poiseuille_flow", "fluid.viscosity_g_cm_s=0", "fluid.viscosity_g_cm_s: 0 is out of range"),
    ("poiseuille_flow", "fluid.viscosity_g_cm_s=[1",
     "--set fluid.viscosity_g_cm_s: the value '[1' is not valid YAML"),
    ("poiseuille_flow", "fluid.viscosity=1", "fluid.viscosity: unknown key"),
    ("poiseuille_flow", "viscosity_g_cm_s", "--set viscosity_g_cm_s: expected section.key=value"),
    ("poiseuille_flow", "cells.0.s_star=0.5", "cells: expected a list, got dict"),
    ("demo_shear", "cells.0.s_star=0.5", "--set cells.0.s_star: cells is not a section"),
    ("demo_shear", "cells=[{s_star: 0.7, center_um: [14.0, 1.0]}]", "cells[0].center_um: the cell"),
])
def test_bad_set_override(case, item, expect, tmp_path, capsys, no_mesh):
    out = tmp_path / "out"
    rc = main(["run", str(ROOT / "cases" / f"{case}.yaml"), "--out", str(out), "--set", item])
    cap = capsys.readouterr()
    assert rc == EXIT_BAD_INPUT
    _check_message(cap.err, expect)
    assert not out.exists()


def test_existing_results_folder_untouched(tmp_path, capsys, no_mesh):
    out = tmp_path / "out"
    out.mkdir()
    keep = out / "keep.txt"
    keep.write_text("earlier results\n")
    before = keep.stat().st_mtime_ns
    rc = main(["run", str(ROOT / "cases" / "poiseuille_flow.yaml"), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == EXIT_BAD_INPUT
    _check_message(cap.err, "results folder exists and is not empty; use --overwrite")
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert keep.read_text() == "earlier results\n" and keep.stat().st_mtime_ns == before


def test_resume_without_results_folder(tmp_path, capsys, no_mesh):
    out = tmp_path / "out"
    rc = main(["run", str(ROOT / "cases" / "poiseuille_flow.yaml"), "--out", str(out),
               "--resume"])
    cap = capsys.readouterr()
    assert rc == EXIT_BAD_INPUT
    _check_message(cap.err, "nothing to resume")
    assert not out.exists()


def test_usage_errors_exit_2(capsys):
    for argv in (["run", "cases/demo_shear.yaml"], ["frobnicate"], []):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
    capsys.readouterr()


# --- a handful end to end, as real processes --------------------------------------------------

SUBPROCESS_CASES = ["empty.yaml", "yaml_syntax_error.yaml", "not_utf8.yaml", "viscosity_zero.yaml",
                    "unknown_key_yaml11_bool.yaml", "huge_integer.yaml", "cells_overlap.yaml"]


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    path = [str(ROOT), os.environ.get("PYTHONPATH", "")]  # this checkout, whatever the cwd
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in path if p))
    return subprocess.run([sys.executable, "-m", "fem_rbc", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("case, expect", _params(BAD / n for n in SUBPROCESS_CASES))
def test_subprocess_run_rejects(case, expect, tmp_path):
    out = tmp_path / "out"
    res = _cli("run", str(case), "--out", str(out), cwd=tmp_path)
    assert res.returncode == EXIT_BAD_INPUT, res.stderr
    _check_message(res.stderr, expect)
    assert res.stdout == ""
    assert not out.exists()


def test_subprocess_missing_case_file(tmp_path):
    out = tmp_path / "out"
    res = _cli("run", "no_such_case.yaml", "--out", str(out), cwd=tmp_path)
    assert res.returncode == EXIT_BAD_INPUT
    _check_message(res.stderr, "no_such_case.yaml: case file not found")
    assert not out.exists()


def test_subprocess_existing_results_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("earlier results\n")
    res = _cli("run", str(ROOT / "cases" / "poiseuille_flow.yaml"), "--out", str(out),
               cwd=tmp_path)
    assert res.returncode == EXIT_BAD_INPUT, res.stderr
    _check_message(res.stderr, "results folder exists and is not empty")
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    assert (out / "keep.txt").read_text() == "earlier results\n"


@pytest.mark.parametrize("name", ["s_star_above_one.yaml", "cells_overlap.yaml"])
def test_subprocess_info_rejects(name, tmp_path):
    expect, _ = _header(BAD / name)
    res = _cli("info", str(BAD / name), cwd=tmp_path)
    assert res.returncode == EXIT_BAD_INPUT, res.stderr
    _check_message(res.stderr, expect)
    assert res.stdout == ""
