"""Reading the six-axis test's outcome: pose change per phase, held / failed-phase verdicts, and the functional
finger's contact force on the object's functional part (SR_func).
"""

from __future__ import annotations

import numpy as np

from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.rotations import quat_mul

_CONJUGATE = np.array([-1.0, -1.0, -1.0, 1.0])


def quat_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] between quaternion arrays ``[..., 4]`` (xyzw; float64, robust near 0): of the relative
    rotation ``r = a⁻¹ ⊗ b``, ``2 atan2(|r.xyz|, |r.w|)``."""
    r = quat_mul(a.astype(np.float64) * _CONJUGATE, b.astype(np.float64))
    rx, ry, rz, rw = r[..., 0], r[..., 1], r[..., 2], r[..., 3]
    return 2.0 * np.arctan2(np.sqrt(rx * rx + ry * ry + rz * rz), np.abs(rw))


def phase_verdicts(disp: np.ndarray, rot: np.ndarray, cfg) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Verdicts from the displacement [m] and rotation [rad] from the settled pose at the end of each phase, both
    ``[W, 6]``: returns ``(success [W] bool, failed_phase [W] int32 (−1: held throughout), disp, rot)`` with
    non-finite values replaced by inf (a world whose simulation blew up fails)."""
    finite = np.isfinite(disp).all(axis=1) & np.isfinite(rot).all(axis=1)
    disp = np.where(np.isfinite(disp), disp, np.inf)
    rot = np.where(np.isfinite(rot), rot, np.inf)
    held = (disp < cfg.max_displacement) & (rot < np.deg2rad(cfg.max_rotation_deg))
    success = held.all(axis=1) & finite
    failed = np.where(success, -1, np.argmin(held, axis=1)).astype(np.int32)
    return success, failed, disp, rot


def settle_verdict(settle_disp: np.ndarray, settle_rot: np.ndarray, cfg) -> np.ndarray:
    """Did the settle phase (closing and squeeze, no force) leave the object near its grasp pose? ``[W]`` bool from
    the centre-of-mass displacement [m] and rotation [rad] of settling, against ``max_settle_displacement`` and
    ``max_settle_rotation_deg`` (non-finite motion: no)."""
    return (np.asarray(settle_disp) < cfg.max_settle_displacement) & (
        np.asarray(settle_rot) < np.deg2rad(cfg.max_settle_rotation_deg))


def grasp_func_force(func: np.ndarray, finger: np.ndarray, finger_count: int) -> np.ndarray:
    """Per world, the functional force [N] that counts: that of the grasp's functional finger ``finger [W]``, or
    the strongest of the ``finger_count`` functional fingers where ``finger`` is −1. ``func [W, F]`` from
    :func:`functional_force` averaged over the samples. Returns [W] float64."""
    W = len(finger)
    if not finger_count:
        return np.zeros(W)
    f = np.where(finger[:, None] >= 0, 0.0, func)
    has = finger >= 0
    f[has, 0] = func[has, np.clip(finger[has], 0, func.shape[1] - 1)]
    return f.max(axis=1)


class FaceLabeler:
    """Is a contact point (object frame) on the object's functional part? Answered with a KD-tree over a dense
    sampling of the functional faces (spacing ≈ ``radius`` / 2, plus their vertices), so that contacts on an edge
    between parts count when they touch the functional side."""

    def __init__(self, asset: ObjectAsset, radius: float, seed: int = 0, max_samples: int = 200_000):
        from scipy.spatial import cKDTree

        v = np.asarray(asset.vertices, dtype=np.float64)
        f = np.asarray(asset.faces, dtype=np.int64)
        labels = (np.zeros(len(f), dtype=np.int32) if asset.face_labels is None
                  else np.asarray(asset.face_labels, dtype=np.int32))
        func = f[labels == PartLabel.FUNCTIONAL]
        self.has_functional = len(func) > 0
        self.radius = radius
        if not self.has_functional:
            return
        tri = v[func]
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        count = int(np.clip(area.sum() / (0.5 * radius) ** 2, 1, max_samples))
        rng = np.random.default_rng(seed)
        pick = rng.choice(len(func), size=count, p=area / area.sum()) if area.sum() > 0 else np.zeros(0, int)
        w = rng.dirichlet(np.ones(3), size=len(pick))
        pts = np.einsum("nk,nkd->nd", w, tri[pick])
        self.tree = cKDTree(np.concatenate([pts, v[np.unique(func)], tri.mean(axis=1)]))

    def near_functional(self, points: np.ndarray) -> np.ndarray:
        """True where the functional surface is within ``radius`` [m] of a point, [N] bool."""
        if not self.has_functional or len(points) == 0:
            return np.zeros(len(points), dtype=bool)
        dist, _ = self.tree.query(points)
        return dist < self.radius


def functional_force(contacts, observables, shapes_per_world: int, obj_shapes: set, finger_shapes,
                      labelers: list[FaceLabeler], world_object: np.ndarray, W: int) -> np.ndarray:
    """Per world and functional finger, the summed contact force magnitude [N] between the finger's shapes and the
    object at contact points on the object's functional part. Returns [W, F]."""
    F = max(1, len(finger_shapes))
    out = np.zeros((W, F))
    if not finger_shapes or not any(lab.has_functional for lab in labelers):
        return out
    # The contact-force observable can hold fewer rows than the contact buffer: read what both have.
    n = min(int(contacts.rigid_contact_count.numpy()[0]), observables.contact_f.shape[0],
            contacts.rigid_contact_shape0.shape[0])
    if n == 0:
        return out
    # Copy only the filled rows to the host (the buffers hold nconmax rows per world).
    s0 = contacts.rigid_contact_shape0[:n].numpy()
    s1 = contacts.rigid_contact_shape1[:n].numpy()
    p0 = contacts.rigid_contact_point0[:n].numpy()
    p1 = contacts.rigid_contact_point1[:n].numpy()
    fvec = observables.contact_f[:n].numpy()[:, :3]
    valid = (s0 >= 0) & (s1 >= 0)
    world = np.where(valid, s0 // shapes_per_world, -1)
    l0, l1 = s0 % shapes_per_world, s1 % shapes_per_world
    is_obj0 = np.isin(l0, list(obj_shapes))
    is_obj1 = np.isin(l1, list(obj_shapes))
    other = np.where(is_obj0, l1, l0)
    obj_point = np.where(is_obj0[:, None], p0, p1)  # contact point in the object body frame
    touching = valid & (is_obj0 ^ is_obj1)
    if not np.any(touching):
        return out
    on_func = np.zeros(n, dtype=bool)
    contact_object = np.where(touching, world_object[np.clip(world, 0, W - 1)], -1)
    for o, labeler in enumerate(labelers):
        sel = touching & (contact_object == o)
        if sel.any():
            on_func[sel] = labeler.near_functional(obj_point[sel].astype(np.float64))
    mag = np.linalg.norm(fvec, axis=1)
    for fi, shapes in enumerate(finger_shapes):
        sel = on_func & np.isin(other, shapes)
        np.add.at(out[:, fi], world[sel], mag[sel])
    return out
