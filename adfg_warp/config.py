"""Config loading: packaged YAML defaults, a user YAML file on top, then ``key.sub=value`` overrides."""

from __future__ import annotations

import copy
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


def load_stage_config(stage: str, user_file: str | Path | None = None, overrides: list[str] | None = None) -> dict[str, Any]:
    """Defaults of ``configs/<stage>.yaml``, then the user's file, then overrides."""
    cfg = load_yaml(config_path(f"{stage}.yaml"))
    if user_file is not None:
        cfg = merge(cfg, load_yaml(user_file), source=str(user_file))
    for text in overrides or []:
        cfg = merge(cfg, parse_override(text), source=f"override {text!r}")
    return cfg
