"""Inference of ScaleADFG-Net: grasps for objects at given scales, measured with the synthesis metrics (optionally
refined by the synthesis optimizer) and written in the dataset schema of ``synth``.

Per (object, size) target: the object's seeded surface sample (the training sampler) scaled to the size, ``K``
prior samples ``z ~ N(0, I)`` (seeded), one batched forward pass (decoder + FK); then the synthesis stage's own
optimizer (``refine_steps`` Adam steps, 0 = none) and metrics/filters (``synthesis.batch``) give every record field.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from adfg_warp.config import load_stage_config
from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import ConfigError
from adfg_warp.hands.model import HandModel
from adfg_warp.learning.checkpoint import Checkpoint
from adfg_warp.learning.data import object_seed, sample_object
from adfg_warp.learning.model import ScaleADFGNet
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.synthesis.batch import LOSS_TERMS, _records
from adfg_warp.synthesis.context import SynthContext
from adfg_warp.synthesis.init import InitialGrasps
from adfg_warp.synthesis.optimize import optimize
from adfg_warp.synthesis.pipeline import config_for_hand, dataset_config


@dataclass
class Target:
    """One object at one size to predict grasps for."""

    base: ObjectAsset
    """The object at its stored size (canonical frame, labelled faces)."""
    size: float
    """Target OBB largest extent [m]."""
    scale_index: int
    """Index in the category's scale grid (−1 for a size between grid points)."""
    scale_sizes: np.ndarray
    """The object's scale grid [scale_count] [m] (its ``/objects/scale_sizes`` row)."""
    extent: float
    """The stored mesh's OBB largest extent [m] (``size / extent`` is the scale factor)."""
    scale: float = -1.0
    """The requested (possibly fractional) scale index."""


def scale_size(sizes: np.ndarray, scale: float) -> tuple[float, int]:
    """Size [m] at a (possibly fractional) scale index of a log-spaced grid, and the integer index (−1 between)."""
    sizes = np.asarray(sizes, np.float64)
    if not 0 <= scale <= len(sizes) - 1:
        raise ConfigError(f"--scale {scale}: must lie in 0..{len(sizes) - 1} (the scale grid's indices; fractions "
                          "interpolate between sizes)")
    lo = int(np.floor(scale))
    hi = min(lo + 1, len(sizes) - 1)
    t = scale - lo
    size = float(np.exp((1 - t) * np.log(sizes[lo]) + t * np.log(sizes[hi])))
    return size, (lo if t == 0 else -1)


def synth_config(hand: str, refine_steps: int) -> dict:
    """The packaged synthesis config for ``hand`` with ``optimize.steps = refine_steps``."""
    cfg = config_for_hand(load_stage_config("synth"), hand)
    return {**cfg, "optimize": {**cfg["optimize"], "steps": int(refine_steps)}}


class Predictor:
    """A trained network ready for inference on ``device``."""

    def __init__(self, ckpt: Checkpoint, device: str = "cpu"):
        self.ckpt = ckpt
        self.device = device
        self.spec = ckpt.spec()
        self.net: ScaleADFGNet = ckpt.build_model().to(device).eval()
        self._hand: HandModel | None = None

    def clouds(self, targets: list[Target]) -> tuple[torch.Tensor, torch.Tensor]:
        """Object points ``[E, N, 3]`` (at each target's size) and features ``[E, N, D]``."""
        dc = self.ckpt.config["data"]
        pts, feats = [], []
        for t in targets:
            c = sample_object(t.base.vertices, t.base.faces, t.base.face_labels, count=int(dc["object_points"]),
                              features=str(dc["features"]), seed=object_seed(t.base.name, self.ckpt.seed),
                              name=t.base.name)
            pts.append(c.points * np.float32(t.size / t.extent))
            feats.append(c.features)
        return torch.as_tensor(np.stack(pts)), torch.as_tensor(np.stack(feats))

    @torch.no_grad()
    def sample_q(self, points: torch.Tensor, features: torch.Tensor, grasps: int, seed: int,
                 batch_size: int) -> tuple[np.ndarray, float]:
        """``grasps`` prior samples per target → ``q [E·K, 9+dof]`` (target-major) and the forward seconds
        (device-synchronised): the object encoder once per target (its condition does not depend on ``z``), then
        the decoder and the FK of the hand points once per grasp, ``batch_size`` at a time."""
        E = points.shape[0]
        z = torch.randn(E * grasps, self.net.latent, generator=torch.Generator().manual_seed(int(seed)))
        owner = torch.arange(E).repeat_interleave(grasps)
        out = []
        t0 = time.perf_counter()
        c = torch.cat([self.net.condition(points[s:s + batch_size].to(self.device),
                                          features[s:s + batch_size].to(self.device))
                       for s in range(0, E, batch_size)])
        owner = owner.to(self.device)
        for s in range(0, E * grasps, batch_size):
            q = self.net.decode(c[owner[s:s + batch_size]], z[s:s + batch_size].to(self.device))
            self.net.hand_points(q)  # the forward pass includes FK (what a consumer of hand points pays)
            out.append(q.cpu())
        if str(self.device).startswith("cuda"):
            torch.cuda.synchronize(self.device)
        return torch.cat(out).numpy().astype(np.float32), time.perf_counter() - t0

    def records(self, targets: list[Target], grasps: int, *, seed: int, refine_steps: int = 0,
                batch_size: int = 1024) -> tuple[dict, float]:
        """Per-grasp records (every ``/grasps`` field ``synth`` writes, ``object_name`` included) of ``grasps``
        predictions per target, and the network's forward seconds."""
        if not targets:
            raise ConfigError("nothing to predict: no objects selected")
        points, features = self.clouds(targets)
        q, seconds = self.sample_q(points, features, grasps, seed, batch_size)
        if self._hand is None:
            self._hand = HandModel.from_spec(self.spec, self.device, seed=self.ckpt.seed)
        assets = [scaled(t) for t in targets]
        ctx = SynthContext.build(self._hand, self.spec, assets, synth_config(self.spec.name, refine_steps),
                                 self.device)
        entry = np.repeat(np.arange(len(targets), dtype=np.int32), grasps)
        finger = ctx.object_finger[entry].astype(np.int32)
        result = optimize(ctx, q, entry, finger)
        rec = _records(ctx, InitialGrasps(q0=q, finger=finger, option=np.full(len(q), -1, np.int32)), result)
        rec["object_name"] = [targets[e].base.name for e in entry]
        rec["scale_index"] = np.array([targets[e].scale_index for e in entry], np.int16)
        rec["object_scale"] = np.array([targets[e].size for e in entry], np.float32)
        rec["scale_factor"] = np.array([targets[e].size / targets[e].extent for e in entry], np.float32)
        rec["unit_id"] = np.zeros(len(entry), np.int32)
        rec["entry"] = entry
        return rec, seconds


def scaled(t: Target) -> ObjectAsset:
    """The target's object at its size: the stored mesh × ``size / extent`` (as ``validate`` scales it)."""
    b = t.base
    vertices = np.asarray(b.vertices, np.float64) * (t.size / t.extent)
    return ObjectAsset(name=b.name, category=b.category, vertices=vertices,
                       faces=b.faces, face_labels=b.face_labels, source=b.source, seed=b.seed)


def object_rows(targets: list[Target]) -> list[dict]:
    """The ``/objects`` rows of the distinct objects of ``targets`` (as ``synth`` writes them)."""
    rows, seen = [], set()
    for t in targets:
        b = t.base
        if b.name in seen:
            continue
        seen.add(b.name)
        rows.append({"name": b.name, "category": b.category, "source": b.source,
                     "seed": -1 if b.seed is None else int(b.seed), "file_hash": str(b.meta.get("file_hash", "")),
                     "extent": t.extent, "scale_sizes": np.asarray(t.scale_sizes), "vertices": b.vertices,
                     "faces": b.faces, "face_labels": b.face_labels, "raw_to_canonical": b.raw_to_canonical})
    return rows


def write_predictions(out: str | Path, predictor: Predictor, targets: list[Target], rec: dict, *,
                      model_path: str, request: dict, overwrite: bool = False) -> Path:
    """Write records as a complete dataset in the ``synth`` schema (``validate`` and ``dataset`` work on it)."""
    spec, ckpt = predictor.spec, predictor.ckpt
    scale_counts = {len(t.scale_sizes) for t in targets}
    if len(scale_counts) != 1:
        raise ConfigError(f"targets have scale grids of different lengths {sorted(scale_counts)}; predict them "
                          "into separate files")
    refine = int(request.get("refine_steps", 0))
    config = {"source": "adfg-warp predict", "model": str(model_path), "model_step": ckpt.step,
              "model_git_rev": ckpt.git_rev, "learning": ckpt.config, "request": request,
              "synth": dataset_config(synth_config(spec.name, refine))}
    plan_hash = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()[:16]
    fields = {k: v for k, v in rec.items() if k != "entry"}
    store = GraspStore.create(out, hand=spec.name, hand_spec=ckpt.hand_spec,
                              joint_names=[j.name for j in spec.joints if j.movable], dof_names=spec.dof_names,
                              functional_fingers=[f.name for f in spec.functional], loss_terms=list(LOSS_TERMS),
                              scale_count=scale_counts.pop(), config=config, plan_hash=plan_hash,
                              overwrite=overwrite)
    try:
        store.commit_unit(0, fields, object_rows(targets), synthesized=np.asarray(rec["reject_mask"]))
        store.mark_complete()
    finally:
        store.close()
    return Path(out)


def dataset_targets(path: str | Path, *, category: str | None = None, objects: list[str] | None = None,
                    scales: list[float] | None = None) -> list[Target]:
    """Targets from a dataset's stored objects: the given (fractional) scale indices, else every (object, scale)
    its grasps cover; only objects of ``category`` / named in ``objects`` when given."""
    store = GraspStore.open(path)
    obj = store.read_objects()
    g = store.read_grasps(["object_index", "scale_index"])
    targets = []
    for o in range(len(obj["name"])):
        name, cat = str(obj["name"][o]), str(obj["category"][o])
        if (category is not None and cat != category) or (objects is not None and name not in objects):
            continue
        v, f, lab = store.object_mesh(o)
        base = ObjectAsset(name=name, category=cat, vertices=np.asarray(v, np.float64),
                           faces=np.asarray(f, np.int64), face_labels=np.asarray(lab, np.int8),
                           source=str(obj["source"][o]), seed=int(obj["seed"][o]) if obj["seed"][o] >= 0 else None,
                           meta={"file_hash": str(obj["file_hash"][o]),
                                 "raw_to_canonical": np.asarray(obj["raw_to_canonical"][o])})
        sizes, extent = np.asarray(obj["scale_sizes"][o], np.float64), float(obj["extent"][o])
        wanted = scales if scales is not None else sorted(set(g["scale_index"][g["object_index"] == o].tolist()))
        for s in wanted:
            size, index = scale_size(sizes, float(s))
            targets.append(Target(base=base, size=size, scale_index=index, scale_sizes=sizes, extent=extent,
                                  scale=float(s)))
    return targets
