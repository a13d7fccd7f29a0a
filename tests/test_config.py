"""fem_rbc.config: valid cases load and round-trip, every field is documented, --set overrides,
frozen dataclasses, and error messages that name the key and the allowed range (in-process)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import get_args, get_type_hints

import pytest
import yaml

from fem_rbc import config
from fem_rbc.config import CaseConfig, ConfigError, apply_override, from_dict, load, to_dict

ROOT = Path(__file__).resolve().parent.parent
CASES = sorted((ROOT / "cases").glob("*.yaml"))


def _sections():
    """(dataclass, key prefix) for every section, a cell entry included."""
    hints = get_type_hints(CaseConfig)
    out = [(CaseConfig, "")]
    for f in dataclasses.fields(CaseConfig):
        typ = hints[f.name]
        if dataclasses.is_dataclass(typ):
            out.append((typ, f.name))
        elif get_args(typ) and dataclasses.is_dataclass(get_args(typ)[0]):
            out.append((get_args(typ)[0], f"{f.name}[0]"))
    return out


def _nest(prefix: str, name: str, value) -> dict:
    """The raw mapping that sets one field, e.g. ("fluid", "mu", 1) -> {"fluid": {"mu": 1}}."""
    if prefix == "":
        return {name: value}
    if prefix.endswith("[0]"):  # an entry of a list section: cells, particles
        return {prefix[:-3]: [{name: value}]}
    return {prefix: {name: value}}


def _numeric_fields():
    out = []
    for cls, prefix in _sections():
        hints = get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if hints[f.name] in (int, float):
                out.append(pytest.param(prefix, f.name, dict(f.metadata), hints[f.name],
                                        id=f"{prefix or 'top'}.{f.name}"))
    return out


def _message(data) -> str:
    with pytest.raises(ConfigError) as exc:
        from_dict(data)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


# --- valid cases ------------------------------------------------------------------------------

def test_there_are_cases():
    assert len(CASES) >= 3


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.name)
def test_valid_case_loads_and_round_trips(path, tmp_path):
    cfg = load(path)
    assert isinstance(cfg, CaseConfig)
    d = to_dict(cfg)
    assert from_dict(d) == cfg
    assert to_dict(from_dict(d)) == d
    # the resolved config.yaml a run writes must load back to the same case
    resolved = tmp_path / "config.yaml"
    resolved.write_text(yaml.safe_dump(d, sort_keys=False))
    assert load(resolved) == cfg


def test_defaults_are_valid_and_round_trip():
    cfg = CaseConfig()
    assert from_dict({}) == cfg
    assert from_dict(to_dict(cfg)) == cfg
    with_cell = from_dict({"cells": [{}]})
    assert with_cell.cells == (config.CellConfig(),)
    assert from_dict(to_dict(with_cell)) == with_cell


def test_to_dict_is_plain_yaml():
    d = to_dict(load(ROOT / "cases" / "demo_shear.yaml"))
    assert isinstance(d["cells"], list) and isinstance(d["cells"][0]["center_um"], list)
    yaml.safe_dump(d)  # no tuples or other Python-only types


def test_empty_section_means_defaults():
    assert from_dict({"fluid": None, "ib": {}}) == CaseConfig()


@pytest.mark.parametrize("text, key, value", [
    ("time: {dt_ms: 1e-5, end_time_ms: 1E-3}", "dt_ms", 1e-5),
    ("time: {dt_ms: 2.0e-5, end_time_ms: 1.0}", "dt_ms", 2e-5),
    ("time: {dt_ms: .5e-5, end_time_ms: 1.0}", "dt_ms", 0.5e-5),
])
def test_exponent_floats_without_dot_or_sign(text, key, value, tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(text + "\n")
    assert getattr(load(path).time, key) == pytest.approx(value, rel=1e-15)


def test_yaml_merge_keys_may_be_overridden(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("time:\n  <<: {dt_ms: 1.0e-5, end_time_ms: 1.0}\n  dt_ms: 2.0e-5\n")
    cfg = load(path)
    assert (cfg.time.dt_ms, cfg.time.end_time_ms) == (2e-5, 1.0)


# --- documentation ----------------------------------------------------------------------------

@pytest.mark.parametrize("cls", [c for c, _ in _sections()], ids=lambda c: c.__name__)
def test_every_field_is_documented(cls):
    for f in dataclasses.fields(cls):
        doc = f.metadata.get("doc")
        assert isinstance(doc, str) and doc.strip(), f"{cls.__name__}.{f.name} has no doc"


@pytest.mark.parametrize("prefix, name, meta, typ", _numeric_fields())
def test_numeric_defaults_lie_in_their_range(prefix, name, meta, typ):
    cls = {p: c for c, p in _sections()}[prefix]
    default = {f.name: f for f in dataclasses.fields(cls)}[name].default
    assert isinstance(default, typ) and not isinstance(default, bool)
    lo, hi = meta["lo"], meta["hi"]
    assert lo is not None and hi is not None, f"{prefix}.{name} has no range"
    assert lo <= default <= hi and not (meta["lo_open"] and default == lo)


# --- --set overrides --------------------------------------------------------------------------

def _raw(name="demo_shear.yaml") -> dict:
    return yaml.safe_load((ROOT / "cases" / name).read_text())


@pytest.mark.parametrize("item, path, value", [
    ("fluid.viscosity_g_cm_s=0.02", ("fluid", "viscosity_g_cm_s"), 0.02),
    ("time.dt_ms=1e-5", ("time", "dt_ms"), 1e-5),
    ("flow.element=p1_iso_p2", ("flow", "element"), "p1_iso_p2"),
    ("time.stop_when_steady=false", ("time", "stop_when_steady"), False),
    ("name=renamed", ("name",), "renamed"),
    (" channel.points_per_10um =80", ("channel", "points_per_10um"), 80),
    ("guards.max_strain=0.25", ("guards", "max_strain"), 0.25),  # a section not in the file
    ("cells=[]", ("cells",), []),
    ("time.end_time_ms=a=b", ("time", "end_time_ms"), "a=b"),  # split at the first '=' only
])
def test_apply_override(item, path, value):
    data = _raw()
    apply_override(data, item)
    node = data
    for p in path:
        node = node[p]
    assert node == value
    if path[-1] != "end_time_ms":
        cfg = from_dict(data)
        obj = cfg
        for p in path:
            obj = getattr(obj, p)
        assert obj == (tuple(value) if isinstance(value, list) else value)


def test_override_keeps_the_rest_of_the_section():
    data = _raw()
    before = from_dict(data)
    apply_override(data, "time.dt_ms=1.0e-5")
    cfg = from_dict(data)
    assert cfg.time == dataclasses.replace(before.time, dt_ms=1e-5)
    assert dataclasses.replace(cfg, time=before.time) == before


def test_override_into_an_empty_section():
    data = {"fluid": None}
    apply_override(data, "fluid.density_g_cm3=2.0")
    assert from_dict(data).fluid.density_g_cm3 == 2.0


def test_overrides_through_load():
    cfg = load(ROOT / "cases" / "poiseuille_flow.yaml",
               ["fluid.viscosity_g_cm_s=0.024", "time.end_time_ms=0.01", "channel.length_um=50"])
    assert (cfg.fluid.viscosity_g_cm_s, cfg.time.end_time_ms, cfg.channel.length_um) == \
        (0.024, 0.01, 50.0)
    plain = load(ROOT / "cases" / "poiseuille_flow.yaml")
    assert cfg.flow == plain.flow and cfg.time.dt_ms == plain.time.dt_ms  # untouched


def test_override_is_validated():
    with pytest.raises(ConfigError, match=r"^fluid\.viscosity_g_cm_s: -1 is out of range"):
        load(ROOT / "cases" / "poiseuille_flow.yaml", ["fluid.viscosity_g_cm_s=-1"])
    with pytest.raises(ConfigError, match=r"^fluid\.viscosity: unknown key"):
        load(ROOT / "cases" / "poiseuille_flow.yaml", ["fluid.viscosity=1"])


@pytest.mark.parametrize("item, match", [
    ("fluid.viscosity_g_cm_s", r"^--set fluid\.viscosity_g_cm_s: expected section\.key=value$"),
    ("=1", r"^--set =1: expected section\.key=value$"),
    ("fluid.=1", r"^--set fluid\.=1: expected section\.key=value$"),
    (".dt_ms=1", r"^--set \.dt_ms=1: expected section\.key=value$"),
    ("time..dt_ms=1", r"^--set time\.\.dt_ms=1: expected"),
    ("name.first=x", r"^--set name\.first: name is not a section$"),
    ("time.dt_ms.value=1", r"^--set time\.dt_ms\.value: dt_ms is not a section$"),
    ("cells.0.s_star=0.5", r"^--set cells\.0\.s_star: cells is not a section$"),
    ("fluid.viscosity_g_cm_s=[1", r"^--set fluid\.viscosity_g_cm_s: the value '\[1' is not valid"),
    ("fluid.viscosity_g_cm_s={a: ", r"^--set fluid\.viscosity_g_cm_s: the value .* not valid YAML"),
])
def test_malformed_override_is_rejected(item, match):
    data = _raw()
    with pytest.raises(ConfigError, match=match) as exc:
        apply_override(data, item)
    assert "\n" not in str(exc.value)


def test_override_on_a_case_that_is_not_a_mapping():
    with pytest.raises(ConfigError, match="^case file: expected a mapping of keys, got list$"):
        apply_override(["name: x"], "name=y")


# --- frozen -----------------------------------------------------------------------------------

def test_configs_are_frozen():
    cfg = load(ROOT / "cases" / "demo_shear.yaml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.fluid.viscosity_g_cm_s = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.cells[0].s_star = 0.9
    assert isinstance(cfg.cells, tuple) and isinstance(cfg.cells[0].center_um, tuple)
    with pytest.raises(TypeError):
        cfg.cells[0].center_um[0] = 1.0  # type: ignore[index]
    hash(cfg)  # frozen and made of tuples: usable as a cache key


# --- error messages ---------------------------------------------------------------------------

def test_out_of_range_message_names_key_and_range():
    assert _message({"fluid": {"viscosity_g_cm_s": 0}}) == \
        "fluid.viscosity_g_cm_s: 0 is out of range; expected a number in (0, 100]"
    assert _message({"channel": {"points_per_10um": 401}}) == \
        "channel.points_per_10um: 401 is out of range; expected a number in [4, 400]"
    assert _message({"cells": [{"s_star": 1.2}]}) == \
        "cells[0].s_star: 1.2 is out of range; expected a number in (0, 1]"
    assert _message({"flow": {"model": "lattice_boltzmann"}}) == \
        "flow.model: 'lattice_boltzmann' is not allowed; expected one of stokes, " \
        "unsteady_stokes, navier_stokes"


@pytest.mark.parametrize("prefix, name, meta, typ", _numeric_fields())
def test_every_range_is_enforced(prefix, name, meta, typ):
    key = f"{prefix}.{name}" if prefix else name
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["lo_open"] else "["
    rng = f"expected a number in {left}{lo}, {hi}]"
    above = typ(hi + 1)
    below = typ(lo) if meta["lo_open"] else typ(lo - 1)
    for bad in (above, below):
        msg = _message(_nest(prefix, name, bad))
        assert msg == f"{key}: {bad!r} is out of range; {rng}", msg
    for bad, text in ((math.nan, "must be finite"), (math.inf, "must be finite"),
                      (True, "expected a number"), ("1", "expected a number"),
                      ([1], "expected a number")):
        if typ is int and isinstance(bad, float):
            text = "expected an integer"  # nan/inf are no integers either
        msg = _message(_nest(prefix, name, bad))
        assert msg.startswith(f"{key}: {text}"), msg


@pytest.mark.parametrize("data, expect", [
    ({"fluid": {"viscosity": 1}}, "fluid.viscosity: unknown key; allowed keys here: "
                                  "density_g_cm3, viscosity_g_cm_s, viscosity_ratio, "
                                  "viscosity_scheme"),
    ({"Name": "x"}, "Name: unknown key; allowed keys here: name, channel"),
    ({True: 1, "verbose": 1}, "True: unknown key"),  # YAML 1.1 `on:` / `yes:` keys
    ({1: "a", "b": 2}, "1: unknown key"),
    ({"cells": [{"s_star": 0.7, "radius": 2}]}, "cells[0].radius: unknown key"),
    ({"cells": [{}, {"centre_um": [1, 2]}]}, "cells[1].centre_um: unknown key"),
    ([], "case file: expected a mapping of keys, got list"),
    ({"fluid": [1, 2]}, "fluid: expected a mapping of keys, got list"),
    ({"cells": {"s_star": 0.7}}, "cells: expected a list, got dict"),
    ({"cells": [0.7]}, "cells[0]: expected a mapping of keys, got float"),
    ({"cells": [{"center_um": [1, 2, 3]}]}, "cells[0].center_um: expected a list of 2 numbers"),
    ({"cells": [{"center_um": "50, 5"}]}, "cells[0].center_um: expected a list of 2 numbers"),
    ({"cells": [{"center_um": [50, "5"]}]}, "cells[0].center_um[1]: expected a number"),
    ({"name": 3}, "name: expected a string, got 3"),
    ({"flow": {"element": 2}}, "flow.element: expected one of taylor_hood, p1_iso_p2, got 2"),
    ({"time": {"stop_when_steady": "yes"}}, "time.stop_when_steady: expected true or false"),
    ({"time": {"output_every": 2.5}}, "time.output_every: expected an integer, got 2.5"),
    ({"channel": {"points_per_10um": 10 ** 400}},
     "channel.points_per_10um: integer of 401 digits is out of range; expected a number in [4"),
    ({"time": {"dt_ms": 1e-3, "end_time_ms": 1e-4}}, "time.end_time_ms: 0.0001 is shorter than"),
    ({"channel": {"length_um": 100.1}}, "channel.length_um: 100.1 um must be an even number"),
    ({"channel": {"length_um": 0.625, "points_per_10um": 64}},
     "channel.length_um: 0.625 um must be an even number (>= 8) of grid steps"),
    ({"cells": [{"center_um": [50, -1]}]}, "cells[0].center_um: y = -1.0 is outside"),
    ({"channel": {"points_per_10um": 8, "length_um": 100, "height_um": 20}},
     "cells[0].r0_um: resolution too coarse for the kernel support"),
])
def test_error_messages(data, expect):
    if "resolution too coarse" in expect:
        data = dict(data, cells=[{}])
    msg = _message(data)
    assert expect in msg, msg


def test_integral_float_is_accepted_for_an_integer():
    cfg = from_dict({"channel": {"points_per_10um": 64.0}})
    assert cfg.channel.points_per_10um == 64 and isinstance(cfg.channel.points_per_10um, int)


@pytest.mark.parametrize("text, expect", [
    ("", "the case file is empty"),
    ("# only a comment\n", "the case file is empty"),
    ("fluid: {density_g_cm3: 1.0\n", "not valid YAML (line 2"),
    ("fluid: {density_g_cm3: 1.0, density_g_cm3: 2.0}\n",
     "not valid YAML (line 1: found duplicate key 'density_g_cm3')"),
    ("time: {dt_ms: 1.0e-5}\ntime: {end_time_ms: 1.0}\n",
     "not valid YAML (line 2: found duplicate key 'time')"),
    ("? [a, b]\n: 1\n", "not valid YAML"),  # unhashable key
    ("name: x\n\tfluid: {}\n", "not valid YAML"),  # tab indent
])
def test_file_level_errors(text, expect, tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load(path)
    msg = str(exc.value)
    assert msg.startswith(str(path)) and expect in msg and "\n" not in msg, msg


def test_not_utf8_and_missing_files(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_bytes(b"name: x\n# 10 \xb5m\n")
    with pytest.raises(ConfigError, match=r"not valid UTF-8 text \(line 2\)$"):
        load(path)
    with pytest.raises(ConfigError, match="case file not found$"):
        load(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="case file not found$"):
        load(tmp_path)


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)
