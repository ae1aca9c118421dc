"""Where grasp candidates come from: a :class:`GraspSource` gives, for an object and its scale, grasp rows ``q``
(``hands.layout``: wrist pose in the object's canonical frame, then joints). :class:`DatasetGrasps` reads an HDF5
dataset's grasps of the closest (object, scale); :class:`ModelGrasps` samples a trained CVAE (``model.pt``) through
``adfg_warp.learning.predict``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from adfg_warp.dataset.integrity import file_sha256
from adfg_warp.errors import DatasetError
from adfg_warp.objects.asset import ObjectAsset


@dataclass(frozen=True)
class Candidates:
    """Grasp candidates for one object, best first."""

    q: np.ndarray
    """Grasp rows [K, 9 + dof] in the object frame of ``asset``."""
    asset: ObjectAsset
    """The object model the grasps were made for, at their scale (the ICP model)."""
    finger: np.ndarray
    """Functional finger per grasp (−1: unknown), [K]."""
    source: str
    """Where they came from (logged)."""
    origin: tuple = ()
    """Per candidate ``(grasp, turn [deg])``: the source's grasp it is and the turn about the object's symmetry
    axis applied to it (:mod:`~adfg_warp.executor.symmetry`); empty: every candidate is its source's grasp."""

    def describe(self, k: int) -> str:
        """How candidate ``k`` is logged."""
        if not self.origin or self.origin[k][1] == 0.0:
            return f"candidate {k}"
        return f"candidate {k} (grasp {self.origin[k][0]} turned {self.origin[k][1]:g}°)"


def hand_points(hand_model, q_rows: np.ndarray, device: str) -> tuple[np.ndarray, np.ndarray]:
    """Hand surface points [B, P, 3] of grasp rows ``q_rows`` in their object frame (our FK kernels) and the link
    index of each point [P]."""
    import warp as wp

    from adfg_warp.hands.fk import link_transforms, transform_points

    m = hand_model
    link_q = link_transforms(m, wp.array(np.asarray(q_rows, np.float32), dtype=float, device=device))
    pts = transform_points(link_q, m.surface_link, m.surface_local).numpy().astype(np.float64)
    return pts, m.surface_link.numpy()


class GraspSource(Protocol):
    """Grasp candidates for the executor."""

    spec: object
    """The hand (:class:`~adfg_warp.hands.spec.HandSpec`) the grasps are for."""

    def candidates(self, category: str | None, name: str | None, size: float | None) -> Candidates:
        """Candidates for the object ``name`` (or the first of ``category``) closest in scale to ``size`` [m]."""

    def digest(self) -> str:
        """A hash of the source (run metadata)."""


def _sha(path: Path) -> str:
    return file_sha256(path)[:16]


class DatasetGrasps:
    """Grasps of an HDF5 dataset (``adfg-warp synth``): accepted ones, those that passed validation first."""

    def __init__(self, path: str | Path):

        from adfg_warp.dataset.store import GraspStore
        from adfg_warp.hands.spec import spec_from_attrs

        self.path = Path(path)
        self.store = GraspStore.open(self.path)
        attrs = self.store.attrs()
        if "hand_spec" not in attrs:
            raise DatasetError(f"{path}: attribute hand_spec missing; the file was not written by `adfg-warp synth`")
        self.spec = spec_from_attrs(attrs, path)
        self.g = self.store.read_grasps(["q", "object_index", "object_scale", "scale_factor", "accepted",
                                         "valid_success", "functional_finger"])
        self.objects = self.store.read_objects()
        if not np.any(self.g["accepted"]):
            raise DatasetError(f"{path}: no accepted grasps; synthesize more (adfg-warp synth --grasps N)")

    def digest(self) -> str:
        return _sha(self.path)

    def candidates(self, category: str | None, name: str | None, size: float | None) -> Candidates:
        g, o = self.g, self.objects
        acc = g["accepted"].astype(bool)
        names, cats = list(o["name"]), list(o["category"])
        if name is not None:
            if name not in names:
                raise DatasetError(f"{self.path}: no object {name!r}; objects: {', '.join(names)}")
            idx = names.index(name)
        else:
            have = [i for i, c in enumerate(cats) if (category is None or c == category) and
                    np.any(acc & (g["object_index"] == i))]
            if not have:
                raise DatasetError(f"{self.path}: no accepted grasps of category {category!r}; categories: "
                                   f"{', '.join(sorted(set(cats)))}")
            idx = have[0]
        rows = np.flatnonzero(acc & (g["object_index"] == idx))
        if len(rows) == 0:
            raise DatasetError(f"{self.path}: object {names[idx]!r} has no accepted grasps")
        scales = g["object_scale"][rows]
        target = float(np.median(scales)) if size is None else size
        best = scales[np.argmin(np.abs(scales - target))]
        rows = rows[scales == best]
        rows = rows[np.argsort(~g["valid_success"][rows].astype(bool), kind="stable")]
        vertices, faces, labels = self.store.object_mesh(idx)
        factor = float(g["scale_factor"][rows[0]])
        asset = ObjectAsset(name=names[idx], category=cats[idx], vertices=np.asarray(vertices, np.float64) * factor,
                            faces=np.asarray(faces, np.int64), face_labels=np.asarray(labels, np.int8))
        return Candidates(np.asarray(g["q"][rows], np.float64), asset, g["functional_finger"][rows].astype(np.int64),
                          f"{self.path.name}:{names[idx]}@{best:.4f}m")


class ModelGrasps:
    """Grasps sampled from a trained ScaleADFG-Net (``model.pt``, ``adfg-warp train``) through
    ``adfg_warp.learning.predict``: ``samples`` prior samples for the object at its size, accepted ones (the
    synthesis filters) first. The object is a procedural one of ``category`` (generator seed ``object_seed``) or
    the mesh file ``name`` (``adfg-warp assets`` format, with part labels)."""

    def __init__(self, path: str | Path, *, samples: int = 16, refine_steps: int = 0, seed: int = 0,
                 object_seed: int = 0, device: str = "cpu"):
        try:
            from adfg_warp.learning.checkpoint import load_checkpoint
            from adfg_warp.learning.predict import Predictor
        except ImportError:
            raise DatasetError(f"{path}: grasps from a model need the learning stage (adfg_warp.learning), which "
                               "this installation does not have; use --grasps-from DATA.h5") from None
        self.path = Path(path)
        self.predictor = Predictor(load_checkpoint(self.path), device)
        self.spec = self.predictor.spec
        self.samples, self.refine_steps, self.seed, self.object_seed = samples, refine_steps, seed, object_seed

    def digest(self) -> str:
        return _sha(self.path)

    def candidates(self, category: str | None, name: str | None, size: float | None) -> Candidates:
        from adfg_warp.learning.predict import Target, scaled
        from adfg_warp.objects.generators import generate
        from adfg_warp.objects.scales import scale_sizes
        from adfg_warp.objects.store import load_asset

        if name is not None:
            base = load_asset(name)
        elif category is not None:
            base = generate(category, self.object_seed)
        else:
            raise DatasetError(f"--grasps-from {self.path}: a model needs --category C or --object MESH")
        sizes = scale_sizes(base.category)
        size = float(sizes[len(sizes) // 2]) if size is None else float(size)
        target = Target(base=base, size=size, scale_index=-1, scale_sizes=sizes, extent=base.extent)
        rec, _ = self.predictor.records([target], self.samples, seed=self.seed, refine_steps=self.refine_steps)
        order = np.argsort(~np.asarray(rec["accepted"], bool), kind="stable")
        finger = np.asarray(rec.get("functional_finger", np.full(len(order), -1)), np.int64)
        return Candidates(np.asarray(rec["q"], np.float64)[order], scaled(target), finger[order],
                          f"{self.path.name}:{base.name}@{size:.4f}m ({int(np.sum(rec['accepted']))} of "
                          f"{len(order)} accepted)")
