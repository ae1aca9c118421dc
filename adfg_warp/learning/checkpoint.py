"""Checkpoints of ScaleADFG-Net: weights, optimizer state, step, config, hand spec, dataset hashes, split, git rev.

One file (``torch.save`` of a plain dict), written to ``<out>.tmp`` and renamed over ``<out>``, so a run killed at
any point leaves the previous checkpoint intact. Loading checks the hand: a checkpoint is only ever used with the
hand (and the exact spec) it was trained for.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from adfg_warp.dataset.store import _git_rev
from adfg_warp.errors import ConfigError
from adfg_warp.hands.spec import HandSpec, load_hand_spec, spec_from_dict, spec_to_dict
from adfg_warp.learning.model import ScaleADFGNet

FORMAT = "adfg-warp-scaleadfg-net"
FORMAT_VERSION = 1


class CheckpointError(ConfigError):
    """A checkpoint that cannot be used here (wrong hand, changed spec, unreadable file); the CLI exits 2."""


@dataclass
class Checkpoint:
    """The content of a checkpoint file (see the module docstring)."""

    hand: str
    hand_spec: str
    """The hand spec the model was trained for (JSON of ``spec_to_dict``)."""
    config: dict
    """The learning config of the run (configs/learning.yaml + user layers)."""
    feature_dim: int
    seed: int
    datasets: list[dict]
    """Per training file: path, plan hash, rows used, sha256 of the rows' ``q``/object/scale."""
    split: dict[str, list[str]]
    """Object names of ``train`` / ``val`` / ``test`` (the split is by object)."""
    model: dict[str, torch.Tensor]
    optimizer: dict | None = None
    step: int = 0
    log: list[dict] = field(default_factory=list)
    git_rev: str = ""

    def spec(self) -> HandSpec:
        return spec_from_dict(json.loads(self.hand_spec), source=f"checkpoint:{self.hand}")

    def build_model(self) -> ScaleADFGNet:
        """The network with this checkpoint's weights (on the CPU, float32)."""
        net = ScaleADFGNet(self.spec(), self.config["model"], feature_dim=self.feature_dim,
                           hand_points=int(self.config["data"]["hand_points"]), seed=self.seed)
        try:
            net.load_state_dict(self.model)
        except RuntimeError as exc:
            raise CheckpointError(f"checkpoint of hand {self.hand!r} (step {self.step}, git {self.git_rev[:10]}): its "
                                  f"weights do not fit this version's network ({str(exc).splitlines()[0]}); retrain "
                                  "the model with this adfg-warp") from None
        return net

    def check_hand(self, hand: str, hand_spec: str, *, where: str) -> None:
        """Refuse a dataset or request of another hand, or of the same hand with another spec."""
        if hand != self.hand:
            raise CheckpointError(f"{where}: hand {hand!r}, but the model was trained for {self.hand!r}; one model "
                                  f"per hand: train one for {hand!r} with `adfg-warp train`")
        if json.loads(hand_spec) != json.loads(self.hand_spec):
            raise CheckpointError(f"{where}: the spec of hand {hand!r} differs from the one the model was trained "
                                  "for (kinematics, limits or point sets changed); retrain the model")

    def save(self, path: str | Path) -> Path:
        """Write atomically (``<path>.tmp`` then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        payload = {"format": FORMAT, "format_version": FORMAT_VERSION, "git_rev": self.git_rev or _git_rev(),
                   **{k: getattr(self, k) for k in ("hand", "hand_spec", "config", "feature_dim", "seed",
                                                    "datasets", "split", "model", "optimizer", "step", "log")}}
        with open(tmp, "wb") as fh:
            torch.save(payload, fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        return path


def load_checkpoint(path: str | Path, *, check_packaged: bool = True) -> Checkpoint:
    """Read a checkpoint; with ``check_packaged``, refuse it when the built-in hand of its name has changed since."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint; make one with `adfg-warp train DATA.h5 --out {path}`")
    try:
        data: dict[str, Any] = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # noqa: BLE001  (torch raises many types for a damaged file)
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a ScaleADFG-Net checkpoint (format {data.get('format')!r})"
                              if isinstance(data, dict) else f"{path}: not a ScaleADFG-Net checkpoint")
    if int(data.get("format_version", 0)) > FORMAT_VERSION:
        raise CheckpointError(f"{path}: checkpoint format {data['format_version']} is newer than this adfg-warp "
                              f"reads ({FORMAT_VERSION}); upgrade adfg-warp")
    ckpt = Checkpoint(**{k: data[k] for k in ("hand", "hand_spec", "config", "feature_dim", "seed", "datasets",
                                              "split", "model", "optimizer", "step", "log", "git_rev")})
    if check_packaged:
        try:
            packaged = json.dumps(spec_to_dict(load_hand_spec(ckpt.hand)))
        except Exception:  # noqa: BLE001  (a hand loaded from a user YAML: only the datasets' spec is checked)
            packaged = None
        if packaged is not None:
            ckpt.check_hand(ckpt.hand, packaged, where=f"{path}: built-in hand {ckpt.hand!r}")
    return ckpt
