"""Training data of the CVAE: object point clouds with per-point features, ground-truth hand point clouds and ``q``.

A :class:`GraspData` reads one or more grasp datasets (HDF5, through the store's read API) into memory: per object
one seeded surface sample (its points scale linearly with the grasp's ``scale_factor``, so every scale reuses it),
per grasp its ``q``. :class:`GraspRows` holds a subset of its rows (a split by object) on the training device as
tensors, so a training step's batch is a few gathers there; :class:`GraspDataset` is the torch ``Dataset`` of the
same items (one item at a time, on the host).
"""

from __future__ import annotations

import hashlib
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from adfg_warp.affordance.sampling import sample_surface
from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import ConfigError, DatasetError

FEATURES = ("labels", "affordance", "none")
"""Per-point object feature kinds (``data.features``)."""


def feature_dim(kind: str) -> int:
    """Width of the per-point features of ``kind``: part one-hot (3), 3 feature PCs (3) or none (0)."""
    if kind not in FEATURES:
        raise ConfigError(f"learning config data.features: {kind!r}; choose from {', '.join(FEATURES)}")
    return 0 if kind == "none" else 3


def object_seed(name: str, seed: int) -> int:
    """The sampling seed of an object: a stable function of its name and the run's seed."""
    return (zlib.crc32(name.encode()) ^ (int(seed) * 0x9E3779B1)) & 0x7FFFFFFF


@dataclass
class ObjectCloud:
    """One object's surface sample at its stored size (canonical frame)."""

    points: np.ndarray
    """Surface points [N, 3] [m] at the stored size (scale with the grasp's ``scale_factor``)."""
    features: np.ndarray
    """Per-point features [N, D] float32 (scale-free)."""


def sample_object(vertices: np.ndarray, faces: np.ndarray, face_labels: np.ndarray, *, count: int, features: str,
                  seed: int, name: str = "object") -> ObjectCloud:
    """A seeded area-uniform surface sample of a mesh and its per-point features (:data:`FEATURES`).

    ``labels``: one-hot of the sampled face's :class:`PartLabel` (other, grasp, functional). ``affordance``: the first
    three principal components of the affordance stage's geometric per-point features of the sample (in the
    object's principal frame; see ``adfg_warp.affordance.features``), each scaled to unit variance."""
    dim = feature_dim(features)
    s = sample_surface(vertices, faces, count, seed=seed, name=name)
    if features == "labels":
        labels = np.asarray(face_labels)[s.face_index]
        feat = np.eye(3, dtype=np.float32)[np.clip(labels, 0, 2)]
    elif features == "affordance":
        from adfg_warp.affordance.features import GeometricConfig, GeometricFeatures
        from adfg_warp.config import load_stage_config

        cfg = GeometricConfig.from_dict(load_stage_config("affordance")["features"])
        raw = GeometricFeatures(cfg, seed=seed).fit(s.points, s.normals).template_features().astype(np.float64)
        raw -= raw.mean(axis=0)
        _, _, vt = np.linalg.svd(raw, full_matrices=False)
        pcs = raw @ vt[:3].T
        pcs = np.pad(pcs, ((0, 0), (0, 3 - pcs.shape[1])))
        feat = (pcs / np.maximum(pcs.std(axis=0), 1e-12)).astype(np.float32)
    else:
        feat = np.zeros((count, dim), np.float32)
    return ObjectCloud(points=s.points.astype(np.float32), features=feat)


def split_objects(names: list[str], *, val_fraction: float, test_fraction: float, seed: int) -> dict[str, list[str]]:
    """Split object names (never grasps) into ``train`` / ``val`` / ``test`` lists, seeded; train keeps ≥ 1."""
    unique = sorted(set(names))
    order = [unique[i] for i in np.random.default_rng(seed).permutation(len(unique))]
    n_test = min(int(round(test_fraction * len(unique))), max(len(unique) - 1, 0))
    n_val = min(int(round(val_fraction * len(unique))), max(len(unique) - 1 - n_test, 0))
    return {"test": sorted(order[:n_test]), "val": sorted(order[n_test:n_test + n_val]),
            "train": sorted(order[n_test + n_val:])}


def select_rows(rows: np.ndarray, category: np.ndarray, scale_index: np.ndarray, *, scales: list[int],
                per_category: int, seed: int) -> np.ndarray:
    """Training rows restricted to the scale indices ``scales`` (all when empty) and to at most ``per_category``
    seeded random grasps per category (all when 0): the data-volume and scale-generalisation studies."""
    rows = np.asarray(rows, np.int64)
    if scales:
        rows = rows[np.isin(scale_index[rows], np.asarray(scales))]
    if per_category > 0:
        rng = np.random.default_rng([int(seed), 1])
        keep = []
        for cat in sorted(set(category[rows].tolist())):
            own = rows[category[rows] == cat]
            keep.append(own if len(own) <= per_category else np.sort(rng.choice(own, per_category, replace=False)))
        rows = np.sort(np.concatenate(keep)) if keep else rows
    return rows


class GraspData:
    """The grasps of one or more datasets of one hand, in memory (see the module docstring).

    Arrays per grasp: ``q [G, 9+dof]``, ``cloud [G]`` (index into :attr:`clouds`), ``scale_factor [G]``,
    ``object_name``, ``category``, ``scale_index``; ``sources`` records (path, row) per grasp."""

    def __init__(self, paths: list[str | Path], data_cfg: dict, *, seed: int = 0):
        if not paths:
            raise ConfigError("no dataset given; pass one or more DATA.h5 files written by `adfg-warp synth`")
        self.features = str(data_cfg["features"])
        self.point_count = int(data_cfg["object_points"])
        self.hand = None
        self.hand_spec: str | None = None
        self.clouds: list[ObjectCloud] = []
        self.meshes: list[tuple] = []
        """Per cloud: (vertices, faces, face_labels, category, name) of its stored mesh."""
        cloud_of: dict[str, int] = {}
        q, cloud, factor, names, cats, scales, hashes = [], [], [], [], [], [], []
        for path in paths:
            store = GraspStore.open(path)
            attrs = store.attrs()
            if self.hand is None:
                self.hand, self.hand_spec = attrs["hand"], attrs["hand_spec"]
            elif attrs["hand"] != self.hand or attrs["hand_spec"] != self.hand_spec:
                raise DatasetError(f"{path}: hand {attrs['hand']!r} differs from the first dataset's {self.hand!r} "
                                   "(or its spec does); one model per hand: train on datasets of one hand")
            g = store.read_grasps(["q", "object_index", "scale_factor", "scale_index", "accepted", "valid_success"])
            keep = np.ones(len(g["q"]), bool)
            if data_cfg["accepted_only"]:
                keep &= g["accepted"].astype(bool)
            if data_cfg["validated_only"]:
                keep &= g["valid_success"].astype(bool)
            rows = np.nonzero(keep)[0]
            objects = store.read_objects()
            for o in sorted(set(g["object_index"][rows].tolist())):
                name = str(objects["name"][o])
                if name not in cloud_of:
                    v, f, lab = store.object_mesh(o)
                    cloud_of[name] = len(self.clouds)
                    self.meshes.append((v, f, lab, str(objects["category"][o]), name))
                    self.clouds.append(sample_object(v, f, lab, count=self.point_count, features=self.features,
                                                     seed=object_seed(name, seed), name=f"{path}:/objects[{o}]"))
            for r in rows:
                o = int(g["object_index"][r])
                names.append(str(objects["name"][o]))
                cats.append(str(objects["category"][o]))
                cloud.append(cloud_of[names[-1]])
            q.append(g["q"][rows])
            factor.append(g["scale_factor"][rows])
            scales.append(g["scale_index"][rows])
            digest = hashlib.sha256(np.ascontiguousarray(g["q"][rows]).tobytes())
            digest.update(np.ascontiguousarray(g["object_index"][rows]).tobytes())
            digest.update(np.ascontiguousarray(g["scale_factor"][rows]).tobytes())
            hashes.append({"path": str(path), "plan_hash": str(attrs.get("plan_hash", "")), "rows": int(len(rows)),
                           "sha256": digest.hexdigest()})
        self.q = np.concatenate(q).astype(np.float32)
        if not len(self.q):
            raise DatasetError(f"{', '.join(map(str, paths))}: no grasps to train on (accepted_only="
                               f"{data_cfg['accepted_only']}, validated_only={data_cfg['validated_only']}); "
                               "synthesize more, or --set data.accepted_only=false")
        self.cloud = np.asarray(cloud, np.int64)
        self.scale_factor = np.concatenate(factor).astype(np.float32)
        self.scale_index = np.concatenate(scales).astype(np.int64)
        self.object_name = np.asarray(names, dtype=object)
        self.category = np.asarray(cats, dtype=object)
        self.hashes = hashes
        """Per file: path, plan hash, rows used and a sha256 of their ``q``, objects and scales."""

    def rows_of(self, objects: list[str]) -> np.ndarray:
        """Grasp rows whose object is in ``objects``."""
        return np.nonzero(np.isin(self.object_name, np.asarray(list(objects), dtype=object)))[0]


class GraspDataset(torch.utils.data.Dataset):
    """Items of a :class:`GraspData` subset: ``points [N, 3]`` (at the grasp's scale), ``features [N, D]``, ``q``,
    and ``index`` (the row). Hand point clouds come batched from :meth:`ScaleADFGNet.hand_points` (one FK call per
    batch instead of one per item)."""

    def __init__(self, data: GraspData, rows: np.ndarray):
        self.data = data
        self.rows = np.asarray(rows, np.int64)

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        r = int(self.rows[i])
        c = self.data.clouds[self.data.cloud[r]]
        return {"points": torch.from_numpy(c.points * self.data.scale_factor[r]),
                "features": torch.from_numpy(c.features), "q": torch.from_numpy(self.data.q[r]),
                "index": torch.tensor(r)}

    def batch(self, items: np.ndarray) -> dict[str, torch.Tensor]:
        """The items ``items`` (positions in this subset) stacked into one batch."""
        out = [self[int(i)] for i in items]
        return {k: torch.stack([o[k] for o in out]) for k in out[0]}



class GraspRows:
    """A subset of a :class:`GraspData`'s rows as tensors on one device, for batches gathered there.

    Holds the object clouds ``[C, N, 3]`` and features ``[C, N, D]`` once, and per row its cloud, scale factor and
    ``q``; with ``hand_points`` (``q [R, 9+dof]`` → ``[R, P, 3]``, e.g. :meth:`ScaleADFGNet.hand_points`) also every
    row's ground-truth hand points, computed once (in chunks of ``chunk`` rows; ``R × P × 12`` bytes on the device)."""

    def __init__(self, data: GraspData, rows: np.ndarray, device: str, *, hand_points=None, chunk: int = 1024):
        self.rows = np.asarray(rows, np.int64)
        """The :class:`GraspData` rows, in order (host)."""
        self.device = device
        self.points = torch.as_tensor(np.stack([c.points for c in data.clouds]), device=device)
        self.features = torch.as_tensor(np.stack([c.features for c in data.clouds]), device=device)
        self.cloud = torch.as_tensor(data.cloud[self.rows], device=device)
        self.scale_factor = torch.as_tensor(data.scale_factor[self.rows], device=device)
        self.q = torch.as_tensor(data.q[self.rows], device=device)
        self.hand: torch.Tensor | None = None
        """Ground-truth hand points ``[R, P, 3]`` [m] (when built with ``hand_points``)."""
        if hand_points is not None and len(self.rows):
            with torch.no_grad():
                self.hand = torch.cat([hand_points(self.q[s:s + chunk]) for s in range(0, len(self.rows), chunk)])

    def __len__(self) -> int:
        return len(self.rows)

    def batch(self, positions: torch.Tensor) -> dict[str, torch.Tensor]:
        """The rows at ``positions [B]`` (a device tensor of positions into :attr:`rows`): ``points [B, N, 3]`` (at the
        grasp's scale), ``features [B, N, D]``, ``q [B, 9+dof]`` and ``hand [B, P, 3]`` (when cached)."""
        cloud = self.cloud[positions]
        out = {"points": self.points[cloud] * self.scale_factor[positions][:, None, None],
               "features": self.features[cloud], "q": self.q[positions]}
        if self.hand is not None:
            out["hand"] = self.hand[positions]
        return out
