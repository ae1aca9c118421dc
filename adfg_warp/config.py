"""Config loading and checking: packaged YAML defaults, a user YAML file on top, then ``key.sub=value`` overrides,
each layer checked against ``configs/schema.yaml`` (types from the defaults, ranges and allowed values from the
schema) before any work starts.
"""

from __future__ import annotations

import argparse
import copy
import fnmatch
import functools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from adfg_warp.errors import ConfigError


def _config_root() -> Path:
    # Installed wheel: adfg_warp/configs; source checkout or editable install: <repo>/configs.
    packaged = Path(__file__).resolve().parent / "configs"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parent.parent / "configs"


def config_path(*parts: str) -> Path:
    """Path of a packaged config file, e.g. ``config_path("hands", "shadow.yaml")``."""
    return _config_root().joinpath(*parts)


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; raise :class:`ConfigError` naming the file when it is missing or not a mapping."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc.__class__.__name__}: {str(exc).splitlines()[0]})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a YAML mapping at the top level, got {type(data).__name__}")
    return data


def merge(base: dict[str, Any], update: dict[str, Any], *, source: str = "config") -> dict[str, Any]:
    """Recursive merge of ``update`` into a copy of ``base``; unknown keys are an error (typos must not pass)."""
    out = copy.deepcopy(base)
    for key, value in update.items():
        if key not in out:
            raise ConfigError(f"{source}: unknown key {key!r}; known keys: {', '.join(sorted(out))}")
        if isinstance(out[key], dict) and isinstance(value, dict):
            out[key] = merge(out[key], value, source=f"{source}.{key}")
        else:
            out[key] = value
    return out


def parse_override(text: str) -> dict[str, Any]:
    """``"optimize.steps=100"`` → ``{"optimize": {"steps": 100}}`` (the value is parsed as YAML)."""
    if "=" not in text:
        raise ConfigError(f"override {text!r}: expected KEY.SUB=VALUE")
    key, raw = text.split("=", 1)
    value = yaml.safe_load(raw) if raw else None
    out: dict[str, Any] = {}
    node = out
    parts = key.strip().split(".")
    for part in parts[:-1]:
        node[part] = {}
        node = node[part]
    node[parts[-1]] = value
    return out


def load_stage_config(stage: str, user_file: str | Path | None = None,
                      overrides: list[str] | None = None) -> dict[str, Any]:
    """Defaults of ``configs/<stage>.yaml``, then the user's file, then overrides; each layer checked by
    :func:`check_config` (the first bad value raises :class:`ConfigError` naming its key, value, rule and origin)."""
    defaults = load_yaml(config_path(f"{stage}.yaml"))
    cfg = check_config(stage, defaults, defaults, origin=str(config_path(f"{stage}.yaml")))
    if user_file is not None:
        cfg = check_config(stage, merge(cfg, load_yaml(user_file), source=str(user_file)), defaults,
                           origin=str(user_file))
    for text in overrides or []:
        cfg = check_config(stage, merge(cfg, parse_override(text), source=f"override {text!r}"), defaults,
                           origin=f"--set {text}")
    return cfg


# --- schema -------------------------------------------------------------------------------------------------------

_RULE_KEYS = frozenset({"min", "max", "gt", "lt", "choices", "type"})
_SECTION_KEYS = frozenset({"checked_by", "overlay"})
_TYPES: dict[str, type] = {"int": int, "float": float, "str": str, "bool": bool, "list": list}
_TYPE_WORDS = {bool: "true or false", int: "an integer", float: "a number", str: "a string", list: "a list"}


@functools.cache
def _schema() -> dict[str, Any]:
    return load_yaml(config_path("schema.yaml"))


def stage_schema(stage: str) -> dict[str, Any]:
    """The schema section of ``stage`` (``{}`` for a stage without one: type checks only)."""
    return _schema().get(stage) or {}


def _entry(schema: dict[str, Any], key: str) -> dict[str, Any]:
    """The schema entry of ``key``: its own, else the first matching pattern, else ``{}``."""
    if key in schema:
        return schema[key] or {}
    for pattern, entry in schema.items():
        if any(c in pattern for c in "*?[") and fnmatch.fnmatchcase(key, pattern):
            return entry or {}
    return {}


def describe_rule(kind: type, rule: dict[str, Any]) -> str:
    """``"an integer >= 1"``, ``"a number > 0 and <= 1"``, ``"one of grid, mesh"``: what a rule allows."""
    if "choices" in rule:
        return "one of " + ", ".join(str(c) for c in rule["choices"])
    bounds = [f"{op} {rule[key]:g}" for key, op in (("gt", ">"), ("min", ">="), ("lt", "<"), ("max", "<="))
              if key in rule]
    return " ".join([_TYPE_WORDS[kind], " and ".join(bounds)]).strip()


def check_value(value: Any, kind: type, rule: dict[str, Any]) -> Any:
    """``value`` converted to ``kind`` (an integer is a valid number) when it satisfies ``rule``; raise
    ``ValueError`` otherwise (callers add the key and the origin to the message)."""
    if kind is bool:
        ok = isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif kind is float:
        value = _yaml11_float(value)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        value = float(value) if ok else value
    else:
        ok = isinstance(value, kind)
    ok = ok and ("choices" not in rule or value in rule["choices"])
    ok = ok and all(test(value, rule[key]) for key, test in (
        ("min", lambda v, b: v >= b), ("max", lambda v, b: v <= b),
        ("gt", lambda v, b: v > b), ("lt", lambda v, b: v < b)) if key in rule)
    if not ok:
        raise ValueError(describe_rule(kind, rule))
    return value


def _yaml11_float(value: Any) -> Any:
    """``"1e-3"`` → 0.001: YAML 1.1 (PyYAML) reads exponents without a dot as strings; anything else unchanged."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _kind_of(default: Any, rule: dict[str, Any], where: str) -> type | None:
    if "type" in rule:
        return _TYPES[rule["type"]]
    if default is None:
        return None  # no default to derive the type from, and the schema names none: anything goes
    for kind in (bool, int, float, str, list):
        if isinstance(default, kind):
            return kind
    raise ConfigError(f"{where}: default {default!r} has no schema type; give the key a 'type' in configs/schema.yaml")


def check_config(stage: str, cfg: dict[str, Any], defaults: dict[str, Any], *, origin: str) -> dict[str, Any]:
    """A copy of ``cfg`` whose every value has its default's type and satisfies ``configs/schema.yaml``; raise
    :class:`ConfigError` ``"<stage> config KEY = VALUE (from ORIGIN): must be RULE"`` at the first that does not."""
    schema = stage_schema(stage)
    return _check_section(cfg, defaults, schema, (), _Walk(stage, origin, defaults, schema))


class _Walk:
    """What every step of :func:`check_config` needs: the stage, where the values came from, the root sections."""

    def __init__(self, stage: str, origin: str, defaults: dict[str, Any], schema: dict[str, Any]):
        self.stage, self.origin, self.defaults, self.schema = stage, origin, defaults, schema

    def error(self, path: tuple[str, ...], value: Any, allowed: str) -> ConfigError:
        return ConfigError(f"{self.stage} config {'.'.join(path)} = {value!r} (from {self.origin}): must be {allowed}")


def _check_section(value: Any, default: dict, schema: dict, path: tuple[str, ...], walk: _Walk) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise walk.error(path, value, f"a mapping of {', '.join(sorted(default))}")
    if schema.get("checked_by"):
        return copy.deepcopy(value)  # e.g. six_axis: SixAxisConfig.from_dict checks it when the stage reads it
    out = {}
    for key, item in value.items():
        where = (*path, str(key))
        if schema.get("overlay"):  # hand_overrides.<hand>: a partial config of this stage
            out[key] = _check_section(item, walk.defaults, walk.schema, where, walk)
            continue
        if key not in default:
            raise ConfigError(f"{walk.stage} config {'.'.join(where)} (from {walk.origin}): unknown key; known keys "
                              f"of {'.'.join(path) or 'the top level'}: {', '.join(sorted(default))}")
        entry = _entry(schema, key)
        if isinstance(default[key], dict):
            out[key] = _check_section(item, default[key], entry, where, walk)
            continue
        kind = _kind_of(default[key], entry, f"{walk.stage} config {'.'.join(where)}")
        if kind is None:
            out[key] = copy.deepcopy(item)
            continue
        try:
            out[key] = check_value(item, kind, entry)
        except ValueError as exc:
            raise walk.error(where, item, str(exc)) from None
    return out


def _arg_type(kind: type, rule: dict[str, Any], note: str) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        try:
            value = text if kind is str else yaml.safe_load(text)
        except yaml.YAMLError:
            value = text
        try:
            return check_value(value, kind, rule)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{text}: must be {exc}{note}") from None
    parse.__name__ = kind.__name__  # argparse names the type in some messages
    return parse


def config_arg(stage: str, key: str) -> Callable[[str], Any]:
    """An argparse ``type=`` for a flag that sets config key ``key`` (``"optimize.steps"``) of ``stage``: the same
    type and rule as the key, checked while the command line is parsed."""
    default: Any = load_yaml(config_path(f"{stage}.yaml"))
    schema: Any = stage_schema(stage)
    for part in key.split("."):
        default, schema = default[part], _entry(schema, part)
    return _arg_type(_kind_of(default, schema, f"{stage} config {key}") or str, schema, f" ({stage} config {key})")


def flag_arg(command: str, flag: str) -> Callable[[str], Any]:
    """An argparse ``type=`` for a flag that is no config key: its rule is ``flags.<command>.<flag>`` of the schema."""
    rule = (_schema().get("flags") or {}).get(command, {}).get(flag)
    if rule is None or "type" not in rule:
        raise ConfigError(f"configs/schema.yaml: flags.{command}.{flag} needs an entry with a 'type'")
    return _arg_type(_TYPES[rule["type"]], rule, "")
