"""The loss configuration of the grasp energy: term names and columns, weights, numerical options.

The values live once, in ``configs/synth.yaml`` (sections ``weights`` and ``loss_options``), and are documented
once, in docs/synthesis.md ("Loss configuration"). The dataclasses below are their typed form; they hold no
default values of their own: a field left unset takes the packaged YAML value, so no value can drift from it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache
from typing import Any

from adfg_warp.config import load_stage_config
from adfg_warp.errors import ConfigError

TERM_NAMES = ("func", "grasp", "fc", "contact", "ip", "pen", "sp")
"""Columns of the energy buffer: functional Chamfer L_F, grasp Chamfer L_G, force closure L_FC, mean contact
distance, hand-part SDF at object points L_IP, object-grid SDF at hand points (penetration), self-penetration L_SP."""

TERM_WEIGHT = {
    "func": "lambda_f",
    "grasp": "lambda_g",
    "fc": "lambda_fc",
    "contact": "lambda_contact",
    "ip": "lambda_ip",
    "pen": "lambda_pen",
    "sp": "lambda_sp",
}
"""Config key (under ``weights``) of each term's weight."""

CONTACT_QUERIES = ("grid", "mesh")
"""Values of ``LossOptions.contact_query``."""

WEIGHTS_SECTION = "weights"
OPTIONS_SECTION = "loss_options"
"""Sections of the synthesis config that hold the loss configuration."""


def term_column(name: str) -> int:
    """Column of term ``name`` in the energy buffer."""
    return TERM_NAMES.index(name)


class _PackagedDefaults:
    """Dataclass mix-in: fields left ``None`` take the packaged value of the config section ``_section``."""

    _section = ""

    def __post_init__(self):
        missing = [f.name for f in fields(self) if getattr(self, f.name) is None]
        if missing:
            packaged = _packaged_synth_config()[self._section]
            for name in missing:
                value = packaged[name]
                object.__setattr__(self, name, value if isinstance(value, str) else float(value))


@dataclass(frozen=True)
class LossWeights(_PackagedDefaults):
    """Weight of each energy term (``weights`` in configs/synth.yaml); a zero weight skips the term's kernels.
    A field left ``None`` takes the packaged value."""

    _section = WEIGHTS_SECTION
    lambda_f: float | None = None
    lambda_g: float | None = None
    lambda_fc: float | None = None
    lambda_contact: float | None = None
    lambda_ip: float | None = None
    lambda_pen: float | None = None
    lambda_sp: float | None = None

    def of(self, term: str) -> float:
        """The weight of term ``term`` (a :data:`TERM_NAMES` entry)."""
        return float(getattr(self, TERM_WEIGHT[term]))

    @classmethod
    def unit(cls) -> LossWeights:
        """Every weight 1 (the unweighted values that :meth:`GraspEnergy.metrics` reports)."""
        return cls(**{f.name: 1.0 for f in fields(cls)})


@dataclass(frozen=True)
class LossOptions(_PackagedDefaults):
    """Numerical options of the energy (``loss_options`` in configs/synth.yaml; meaning and units in
    docs/synthesis.md). A field left ``None`` takes the packaged value."""

    _section = OPTIONS_SECTION
    fc_eps: float | None = None
    contact_max_dist: float | None = None
    contact_query: str | None = None
    contact_grid_fd_cells: float | None = None
    contact_grid_max_depth_cells: float | None = None
    exact_max_dist_scale: float | None = None
    opposition_palm_weight: float | None = None
    opposition_pinch_weight: float | None = None
    """Weights of the opposition contact of power / pinch grasps (kernels/opposition.py; no :data:`TERM_NAMES`
    column: added to the total only; docs/synthesis.md "Opposition contact"). 0 (default): off."""
    opposition_target: float | None = None


@dataclass(frozen=True)
class LossConfig:
    """Weights and options of one energy."""

    weights: LossWeights
    options: LossOptions

    @classmethod
    def from_config(cls, config: dict[str, Any], *, source: str = "synth config") -> LossConfig:
        """The loss configuration of a (merged) synthesis config: its ``weights`` and ``loss_options`` sections.

        Raises :class:`ConfigError` naming the key when a section or key is missing, unknown, or of the wrong type.
        """
        return cls(weights=_section(LossWeights, config, WEIGHTS_SECTION, source),
                   options=_section(LossOptions, config, OPTIONS_SECTION, source))


def _section(kind, config: dict[str, Any], name: str, source: str):
    section = config.get(name)
    if not isinstance(section, dict):
        raise ConfigError(f"{source}: section {name!r} is missing or not a mapping (see configs/synth.yaml)")
    known = {f.name: f.type for f in fields(kind)}
    unknown, missing = sorted(set(section) - set(known)), sorted(set(known) - set(section))
    if unknown or missing:
        raise ConfigError(f"{source}: {name} has unknown keys {unknown} / lacks keys {missing}; "
                          f"expected {', '.join(known)}")
    values = {}
    for key, type_name in known.items():
        value, text = section[key], str(type_name).startswith("str")
        if text and not isinstance(value, str):
            raise ConfigError(f"{source}: {name}.{key}={value!r}; expected a string")
        if not text and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise ConfigError(f"{source}: {name}.{key}={value!r}; expected a number")
        values[key] = value if text else float(value)
    return kind(**values)


@lru_cache(maxsize=1)
def _packaged_synth_config() -> dict[str, Any]:
    return load_stage_config("synth")


def default_loss_config() -> LossConfig:
    """The packaged defaults (``configs/synth.yaml``): what a synthesis run uses unless its config overrides them."""
    return LossConfig.from_config(_packaged_synth_config(), source="configs/synth.yaml")
