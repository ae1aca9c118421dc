"""The config schema (configs/schema.yaml): every stage config and config-valued flag is checked before any work; a
bad value is one line naming the key, the value and what is allowed, exit 2, and no file is created or changed."""

from __future__ import annotations

import fnmatch
import os

import pytest
import yaml

from adfg_warp.cli import main
from adfg_warp.config import (
    _RULE_KEYS,
    _SECTION_KEYS,
    check_config,
    check_value,
    config_arg,
    config_path,
    describe_rule,
    flag_arg,
    load_stage_config,
    load_yaml,
)
from adfg_warp.errors import ConfigError

SCHEMA = load_yaml(config_path("schema.yaml"))
STAGES = [s for s in SCHEMA if s != "flags"]


def _walk(schema: dict, defaults: dict, where: str):
    """Yield (where, rule) for every leaf rule; assert every schema key names something in the defaults."""
    if set(schema) & _SECTION_KEYS:
        assert set(schema) <= _SECTION_KEYS, where
        return
    for key, entry in schema.items():
        matches = [k for k in defaults if fnmatch.fnmatchcase(k, key)] if any(c in key for c in "*?[") else (
            [key] if key in defaults else [])
        assert matches, f"configs/schema.yaml: {where}.{key} matches no key of the defaults (stale entry)"
        for k in matches:
            if isinstance(defaults[k], dict):
                yield from _walk(entry, defaults[k], f"{where}.{k}")
            else:
                assert set(entry) <= _RULE_KEYS, f"{where}.{k}: unknown rule words {set(entry) - _RULE_KEYS}"
                yield f"{where}.{k}", entry, defaults[k]


@pytest.mark.parametrize("stage", STAGES)
def test_schema_matches_the_defaults_and_the_defaults_pass(stage):
    defaults = load_yaml(config_path(f"{stage}.yaml"))
    assert load_stage_config(stage) == defaults  # defaults are already of their own type: nothing converted
    rules = list(_walk(SCHEMA[stage], defaults, stage))
    assert rules
    for where, rule, default in rules:
        kind = type(default)
        assert check_value(default, kind, rule) == default, where


def test_sections_checked_elsewhere_name_a_real_checker():
    import importlib

    for stage in STAGES:
        for section, entry in SCHEMA[stage].items():
            if isinstance(entry, dict) and "checked_by" in entry:
                module, name = entry["checked_by"].rsplit(".", 1)
                assert hasattr(getattr(importlib.import_module(module), name), "from_dict"), (stage, section)


def test_list_defaults_take_lists():
    defaults = {"section": {"pair": [1, 2]}}
    given = {"section": {"pair": [3, 4]}}
    assert check_config("x", given, defaults, origin="t") == given
    with pytest.raises(ConfigError, match=r"x config section.pair = 3 \(from t\): must be a list"):
        check_config("x", {"section": {"pair": 3}}, defaults, origin="t")


def test_flag_rules_have_types():
    for command, flags in SCHEMA["flags"].items():
        for flag, rule in flags.items():
            assert rule.get("type") in ("int", "float", "str", "bool") and set(rule) <= _RULE_KEYS, (command, flag)
            flag_arg(command, flag)


@pytest.mark.parametrize(("stage", "override", "message"), [
    ("synth", "optimize.steps=-5", "synth config optimize.steps = -5 (from --set optimize.steps=-5): must be an "
                                   "integer >= 1"),
    ("synth", "optimize.steps=abc", "synth config optimize.steps = 'abc' (from --set optimize.steps=abc): must be an "
                                    "integer >= 1"),
    ("synth", "optimize.steps=2.5", "optimize.steps = 2.5 (from --set optimize.steps=2.5): must be an integer >= 1"),
    ("synth", "optimize.steps=true", "optimize.steps = True (from --set optimize.steps=true): must be an integer"),
    ("synth", "filter.d_f=-0.001", "synth config filter.d_f = -0.001 (from --set filter.d_f=-0.001): must be a "
                                   "number > 0"),
    ("synth", "filter.d_g=.nan", "filter.d_g = nan (from --set filter.d_g=.nan): must be a number > 0"),
    ("synth", "init.flex=1.5", "init.flex = 1.5 (from --set init.flex=1.5): must be a number >= 0 and <= 1"),
    ("synth", "optimize.beta2=1", "optimize.beta2 = 1 (from --set optimize.beta2=1): must be a number >= 0 and < 1"),
    ("synth", "optimize.cuda_graph=3", "optimize.cuda_graph = 3 (from --set optimize.cuda_graph=3): must be true or "
                                       "false"),
    ("synth", "optimize=5", "synth config optimize = 5 (from --set optimize=5): must be a mapping of beta1, beta2, "),
    ("synth", "weights.lambda_f=-1", "weights.lambda_f = -1 (from --set weights.lambda_f=-1): must be a number >= 0"),
    ("synth", "loss_options.contact_query=bvh", "loss_options.contact_query = 'bvh' (from --set "
                                                "loss_options.contact_query=bvh): must be one of grid, mesh"),
    ("synth", "hand_overrides.allegro.init.axes_flex=2", "synth config hand_overrides.allegro.init.axes_flex = 2 "
                                                         "(from --set hand_overrides.allegro.init.axes_flex=2): must "
                                                         "be a number >= 0 and <= 1"),
    ("synth", "batch.unit_grasps_cpu=0", "batch.unit_grasps_cpu = 0 (from --set batch.unit_grasps_cpu=0): must be an "
                                         "integer >= 1"),
    ("affordance", "features.alignment=best", "affordance config features.alignment = 'best' (from --set "
                                              "features.alignment=best): must be one of none, moments, flips, icp"),
    ("affordance", "eval.count=0", "affordance config eval.count = 0 (from --set eval.count=0): must be an integer"),
    ("validation", "record.fps=0", "validation config record.fps = 0 (from --set record.fps=0): must be an integer "
                                   ">= 1"),
])
def test_bad_override_is_one_line_naming_key_value_and_rule(stage, override, message):
    with pytest.raises(ConfigError) as exc:
        load_stage_config(stage, None, [override])
    text = str(exc.value)
    assert message in text and "\n" not in text


def test_values_take_the_type_of_their_default():
    cfg = load_stage_config("synth", None, ["filter.d_f=1e-3", "optimize.lr_final=1", "optimize.steps=7"])
    assert cfg["filter"]["d_f"] == 0.001 and type(cfg["filter"]["d_f"]) is float  # YAML 1.1 reads 1e-3 as text
    assert cfg["optimize"]["lr_final"] == 1.0 and type(cfg["optimize"]["lr_final"]) is float
    assert cfg["optimize"]["steps"] == 7 and type(cfg["optimize"]["steps"]) is int
    with pytest.raises(ConfigError, match="unknown key"):
        load_stage_config("synth", None, ["optimize.stepz=5"])


def test_user_file_is_checked_and_named(tmp_path):
    user = tmp_path / "mine.yaml"
    user.write_text(yaml.safe_dump({"optimize": {"steps": 0}}))
    with pytest.raises(ConfigError, match=rf"synth config optimize.steps = 0 \(from {user}\): must be an integer"):
        load_stage_config("synth", user)
    user.write_text(yaml.safe_dump({"optimize": {"steps": 10}}))
    assert load_stage_config("synth", user, ["optimize.lr_joints=0.1"])["optimize"]["steps"] == 10


def test_rule_words_and_argparse_types():
    assert describe_rule(int, {"min": 1}) == "an integer >= 1"
    assert describe_rule(float, {"gt": 0, "max": 1}) == "a number > 0 and <= 1"
    assert describe_rule(str, {"choices": ["grid", "mesh"]}) == "one of grid, mesh"
    assert describe_rule(bool, {}) == "true or false"
    steps = config_arg("synth", "optimize.steps")
    assert steps("12") == 12
    for bad in ("-5", "0", "abc", "1.5"):
        with pytest.raises(Exception, match=rf"{bad}: must be an integer >= 1 \(synth config optimize.steps\)"):
            steps(bad)


def _snapshot(path):
    return path.read_bytes(), os.stat(path).st_mtime_ns


SYNTH = ["synth", "--device", "cpu", "--category", "drill", "--grasps", "1", "--no-progress"]


@pytest.mark.parametrize(("args", "line"), [
    (["--set", "optimize.steps=-5"], "adfg-warp synth: error: synth config optimize.steps = -5 (from --set "
                                     "optimize.steps=-5): must be an integer >= 1"),
    (["--set", "optimize.steps=abc"], "adfg-warp synth: error: synth config optimize.steps = 'abc' (from --set "
                                      "optimize.steps=abc): must be an integer >= 1"),
    (["--set", "filter.d_f=-0.001"], "adfg-warp synth: error: synth config filter.d_f = -0.001 (from --set "
                                     "filter.d_f=-0.001): must be a number > 0"),
    (["--steps", "-5"], "adfg-warp synth: error: argument --steps: -5: must be an integer >= 1 (synth config "
                        "optimize.steps)"),
    (["--steps", "abc"], "adfg-warp synth: error: argument --steps: abc: must be an integer >= 1 (synth config "
                         "optimize.steps)"),
    (["--grasps", "0"], "adfg-warp synth: error: argument --grasps: 0: must be an integer >= 1"),
    (["--scales", "-1"], "adfg-warp synth: error: argument --scales: -1: must be an integer >= 1"),
    (["--objects", "x"], "adfg-warp synth: error: argument --objects: x: must be an integer >= 1"),
    (["--scale-subset", "1,a"], "adfg-warp synth: error: argument --scale-subset: 1,a: must be comma-separated "
                                "integers, e.g. 0,7,14"),
    (["--scales", "3", "--scale-subset", "3"], "adfg-warp synth: error: --scale-subset 3: indices must lie in 0..2 "
                                               "(--scales 3)"),
])
def test_bad_synth_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capfd, args, line):
    fresh, existing = tmp_path / "new.h5", tmp_path / "old.h5"
    existing.write_bytes(b"an earlier dataset")
    before = _snapshot(existing)
    for out in (fresh, existing):
        try:
            code = main([*SYNTH, *args, "--out", str(out)])
        except SystemExit as exc:  # argparse: bad flag values stop while the command line is parsed
            code = exc.code
        captured = capfd.readouterr()
        assert code == 2
        assert captured.err == line + "\n" and captured.out == ""
    assert not fresh.exists() and _snapshot(existing) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.h5"]


def test_bad_validation_config_exits_2_and_leaves_the_file(tmp_path, capfd):
    data = tmp_path / "grasps.h5"
    data.write_bytes(b"not touched")
    before = _snapshot(data)
    for override, line in (("six_axis.dt=-1", "validation config six_axis.dt = -1.0: must be > 0"),
                           ("record.fps=0", "validation config record.fps = 0 (from --set record.fps=0): must be an "
                                            "integer >= 1")):
        assert main(["validate", "--device", "cpu", "--set", override, str(data)]) == 2
        assert capfd.readouterr().err == f"adfg-warp validate: error: {line}\n"
    assert _snapshot(data) == before and sorted(p.name for p in tmp_path.iterdir()) == ["grasps.h5"]


def test_bad_affordance_config_exits_2(tmp_path, capfd):
    assert main(["affordance", "eval", "--device", "cpu", "--set", "features.alignment=best"]) == 2
    err = capfd.readouterr().err
    assert err == ("adfg-warp affordance: error: affordance config features.alignment = 'best' (from --set "
                   "features.alignment=best): must be one of none, moments, flips, icp\n")
