"""Rotational symmetry of an object model and what the executor does with it.

* :func:`find_symmetry`: the model's turns about one of its principal axes that map its surface onto itself (a
  flashlight's body, a round bottle): surface samples turned by the angle lie within ``tol`` of the surface.
* :func:`turned_candidates`: a grasp of such an object turned about that axis touches the turned surface as the
  original touched the surface, so it is a grasp of the object too (a new approach direction, which may clear the
  table or reach where the original does not). Each turned grasp is checked on the real mesh (no hand point deeper
  inside than the original's deepest, each link that touched still within ``contact_slack`` of the surface); whether
  it still touches the functional part (the part labels do not turn with it) is checked on the part's faces: those
  that do keep their functional finger, the others get −1 and go after every functional candidate.
* :func:`refine_roll`: ICP cannot see a turn about the symmetry axis (only small asymmetric parts break it: the
  flashlight's button, clip or boot). Render-and-compare: the model is ray cast at every turn of the ICP pose into
  each camera and the turn whose depth images agree with the observed ones on the most pixels wins.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import warp as wp

from adfg_warp.hands import layout
from adfg_warp.objects.asset import PartLabel
from adfg_warp.rotations import matrix_from_axis_angle

TURN_ORDERS = (36, 8, 6, 4, 2)
"""Symmetry orders tried, finest first: 10° (a body of revolution), then an octagon, hexagon, square, a flat."""


@dataclass(frozen=True)
class Symmetry:
    """Turns about an axis through ``centre`` along ``axis`` (model frame) that map the model onto itself."""

    centre: np.ndarray
    axis: np.ndarray
    order: int
    """The smallest symmetric turn is 2π / order."""

    def turn(self, angle: float) -> np.ndarray:
        """4×4 model-frame turn by ``angle`` [rad] about the axis."""
        T = np.eye(4)
        T[:3, :3] = matrix_from_axis_angle(self.axis, angle)
        T[:3, 3] = self.centre - T[:3, :3] @ self.centre
        return T


def _surface_samples(vertices: np.ndarray, faces: np.ndarray, count: int, seed: int = 0) -> np.ndarray:
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    f = rng.choice(len(faces), count, p=area / area.sum())
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[f]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])


def mesh_rows(mesh: wp.Mesh, points: np.ndarray, max_dist: float, device: str) -> tuple[np.ndarray, np.ndarray]:
    """(signed point-to-plane residual, distance) of model-frame ``points [N, 3]`` to ``mesh`` (the ICP kernel
    at the identity pose; distance ``max_dist + 1`` beyond ``max_dist``)."""
    from adfg_warp.executor.perception import _rows

    P = wp.array(np.asarray(points, np.float32).reshape(-1, 3), dtype=wp.vec3, device=device)
    r, _, d = _rows(mesh, P, np.eye(4)[None], max_dist, device)
    return r[0], d[0].astype(np.float64)


def find_symmetry(vertices: np.ndarray, faces: np.ndarray, mesh: wp.Mesh, *, tol: float = 0.006,
                  samples: int = 2000, device: str = "cpu") -> Symmetry | None:
    """The finest rotational symmetry about a principal axis of the surface (through the point that the half turn
    maps best): turns by ``2π k / order`` (``order`` from :data:`TURN_ORDERS`, above 2) after which the 95th
    percentile of the samples' distance to the surface is below ``tol`` × the model's largest extent for every k;
    ``None`` when no axis has one."""
    vertices = np.asarray(vertices, np.float64)
    tol = tol * float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
    pts = _surface_samples(vertices, np.asarray(faces, np.int64), samples)
    centre = pts.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov((pts - centre).T))
    best = None
    for a in range(3):
        c, axis = _fit_axis(mesh, pts, centre, vecs[:, a], device)
        for order in TURN_ORDERS:
            sym = Symmetry(c, axis, order)
            ok = True
            for k in range(1, order // 2 + 1):
                T = sym.turn(2 * np.pi * k / order)
                _, d = mesh_rows(mesh, pts @ T[:3, :3].T + T[:3, 3], 4 * tol, device)
                if np.percentile(d, 95) > tol:
                    ok = False
                    break
            if ok:
                if best is None or order > best.order:
                    best = sym
                break
    return best if best is not None and best.order > 2 else None


def _fit_axis(mesh: wp.Mesh, pts: np.ndarray, centre: np.ndarray, axis: np.ndarray, device: str,
              iterations: int = 4, eps: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """The axis moved across itself and tilted so that quarter and half turns map the samples onto the surface
    best (the principal axis through the centroid is off the symmetry axis by the asymmetric parts): Gauss-Newton
    on the point-to-plane residuals of the turned samples over the axis' 4 degrees of freedom, the Jacobian by
    finite differences."""
    def residuals(c, a):
        out = []
        for angle in (0.5 * np.pi, np.pi, 1.5 * np.pi):
            T = Symmetry(c, a, 2).turn(angle)
            r, d = mesh_rows(mesh, pts @ T[:3, :3].T + T[:3, 3], 0.005, device)
            out.append(np.where(d < 0.003, r, 0.0))
        return np.concatenate(out)

    c, a = centre.copy(), axis / np.linalg.norm(axis)
    for _ in range(iterations):
        u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(a, u)

        def moved(p, c=c, a=a, u=u, v=v):
            b = a + p[2] * u + p[3] * v
            return c + p[0] * u + p[1] * v, b / np.linalg.norm(b)

        r0 = residuals(c, a)
        J = np.stack([(residuals(*moved(eps * np.eye(4)[k])) - r0) / eps for k in range(4)], axis=1)
        step = np.linalg.lstsq(J, -r0, rcond=None)[0]
        c, a = moved(step)
    return c, a


def turned_candidates(cand, hand_model, sym: Symmetry, mesh: wp.Mesh, *, turns: int = 12,
                      contact_slack: float = 0.002, depth_slack: float = 0.001, func_dist: float = 0.003,
                      device: str = "cpu"):
    """``cand`` followed by its grasps turned about ``sym``'s axis (``turns`` evenly spaced turns, snapped to
    the symmetry's order) that pass the contact check, those that still touch the functional part first. The
    result's ``origin`` names, per candidate, the original grasp and the turn [deg]."""
    from scipy.spatial import cKDTree

    from adfg_warp.executor.grasps import hand_points

    order = sym.order
    steps = sorted({int(round(k * order / turns)) % order for k in range(1, turns)} - {0})
    if not steps or len(cand.q) == 0:
        return cand
    angles = [2 * np.pi * s / order for s in steps]
    angles.sort(key=lambda a: min(a, 2 * np.pi - a))  # small turns first
    V, F, labels = cand.asset.vertices, cand.asset.faces, cand.asset.face_labels
    func_faces = np.flatnonzero(labels == PartLabel.FUNCTIONAL)
    tree = cKDTree(_surface_samples(V, F[func_faces], 400)) if len(func_faces) else None

    def measure(q):
        pts, link = hand_points(hand_model, q, device)
        r, d = mesh_rows(mesh, pts.reshape(-1, 3), 0.05, device)
        r, d = r.reshape(pts.shape[:2]), d.reshape(pts.shape[:2])
        link_min = np.full((len(q), int(link.max()) + 1), np.inf)
        for li in np.unique(link):
            link_min[:, li] = d[:, link == li].min(axis=1)
        near = np.full(len(q), np.inf)
        if tree is not None:
            dist = tree.query(pts.reshape(-1, 3))[0].reshape(pts.shape[:2])
            for k, f in enumerate(cand.finger):
                mask = finger_mask.get(int(f), slice(None))
                near[k] = dist[k, mask].min()
        return np.where(d <= 0.05, r, np.inf).min(axis=1), link_min, near

    names = list(hand_model.link_names)
    point_link = hand_model.surface_link.numpy()
    finger_mask = {f: np.isin(point_link, [names.index(a.link) for a in finger.anchors])
                   for f, finger in enumerate(getattr(hand_model.spec, "functional", ()))}
    depth0, links0, _ = measure(cand.q)
    base = list(cand.origin) if cand.origin else [(k, 0.0) for k in range(len(cand.q))]
    out_q, out_f, origin = [], [], []
    for a in angles:
        T = sym.turn(a)
        q = cand.q.copy()
        for k in range(len(q)):
            W = np.eye(4)
            W[:3, :3] = _rot(q[k])
            W[:3, 3] = layout.translation(q[k])
            W = T @ W
            q[k] = layout.make_q(W[:3, 3][None], W[:3, :3][None], np.asarray(layout.joints(q[k]))[None])[0]
        depth, links, near = measure(q)
        touched = links0 < 0.003
        ok = (depth >= np.minimum(depth0, 0.0) - depth_slack) & \
             np.all(~touched | (links <= links0 + contact_slack), axis=1)
        for k in np.flatnonzero(ok):
            out_q.append(q[k])
            out_f.append(cand.finger[k] if near[k] <= func_dist else -1)
            origin.append((base[k][0], round(float(np.degrees(a)), 1)))
    if not out_q:
        return cand
    out_f = np.asarray(out_f, np.int64)
    keep = np.argsort(out_f < 0, kind="stable")  # turned grasps that still reach the functional part first
    return replace(cand, q=np.concatenate([cand.q, np.asarray(out_q)[keep]]),
                   finger=np.concatenate([cand.finger, out_f[keep]]),
                   origin=tuple(base) + tuple(origin[i] for i in keep),
                   source=f"{cand.source} +{len(out_q)} turned about its {360 / sym.order:g}° symmetry axis")


def _rot(q_row: np.ndarray) -> np.ndarray:
    from adfg_warp.rotations import rot6d_to_matrix

    return rot6d_to_matrix(np.asarray(layout.rotation6d(q_row), np.float64)[None])[0]


def refine_roll(pose: np.ndarray, frames, mesh: wp.Mesh, sym: Symmetry, points: np.ndarray, *, steps: int = 72,
                tol: float = 0.002, polish: int = 3, polish_iterations: int = 8, trim: float = 0.004,
                margin: float = 0.002, min_turn: float = 15.0, device: str = "cpu") -> tuple[np.ndarray, float, float]:
    """The turn of ``pose`` (model → world) about ``sym``'s axis whose rendered depth agrees best with the
    observed ``frames`` (:class:`~adfg_warp.executor.driver.CameraFrame` with the segmented object's world
    points): per camera the observed points are projected into pixels (nearest depth per pixel), the posed model
    is ray cast into the same pixels, and a pixel agrees when both have a depth within ``tol`` [m]; score =
    agreeing pixels / pixels where either has the object. The ``polish`` best turns (and the unturned pose) get
    ``polish_iterations`` point-to-plane ICP steps on the fused ``points`` (trim ``trim``) and are scored again;
    turns closer than ``min_turn`` [deg] to the ICP pose are not candidates (ICP's error is a whole symmetric step
    or none; the scores of neighbouring turns differ by noise), and a turn replaces the ICP pose only when it scores
    more than ``margin`` above the polished unturned pose and is still ``min_turn`` away from it after polishing
    (measured: 0.0024 and 0.0034 above where 45° wrong ICP poses were corrected). Returns ``(pose, its score, the
    unturned pose's score before polishing)``."""
    from adfg_warp.executor.camera import CameraModel, raycast
    from adfg_warp.executor.perception import _iterate

    views = []
    for f in frames:
        if len(f.points) == 0:
            continue
        E, K = np.asarray(f.extrinsics, np.float64), np.asarray(f.intrinsics, np.float64)
        cam = (np.asarray(f.points, np.float64) - E[:3, 3]) @ E[:3, :3]
        u = np.floor(cam[:, 0] / cam[:, 2] * K[0, 0] + K[0, 2]).astype(int)
        v = np.floor(cam[:, 1] / cam[:, 2] * K[1, 1] + K[1, 2]).astype(int)
        inside = (u >= 0) & (u < f.width) & (v >= 0) & (v < f.height)
        obs = np.full((f.height, f.width), np.inf)
        np.minimum.at(obs, (v[inside], u[inside]), cam[inside, 2])
        fov = float(np.degrees(2 * np.arctan(0.5 * f.width / K[0, 0])))
        views.append((E, CameraModel(width=f.width, height=f.height, fov_deg=fov),
                      np.where(np.isfinite(obs), obs, 0.0)))
    def score(T: np.ndarray) -> float:
        agree = union = 0
        inv = np.linalg.inv(T)
        for E, cam, obs in views:  # the model mesh as it is, seen from the camera moved into the model frame
            rend, _, _ = raycast(mesh, cam, inv @ E, device)
            has_o, has_r = obs > 0, rend > 0
            union += int(np.count_nonzero(has_o | has_r))
            agree += int(np.count_nonzero(has_o & has_r & (np.abs(obs - rend) < tol)))
        return agree / max(union, 1)

    count = steps if sym.order >= 36 else sym.order
    turned = np.stack([pose @ sym.turn(2 * np.pi * k / count) for k in range(count)])
    coarse = np.array([score(T) for T in turned])
    away = np.abs((np.arange(count) / count + 0.5) % 1.0 - 0.5) * 360.0 >= min_turn  # ICP stands for turns near 0
    top = [0] + [int(k) for k in np.argsort(-np.where(away, coarse, -np.inf), kind="stable")[:polish] if away[k]]
    P = wp.array(np.asarray(points, np.float32), dtype=wp.vec3, device=device)
    polished = _iterate(mesh, P, turned[top], np.full(polish_iterations, trim), device)
    fine = np.array([score(T) for T in polished])
    best = int(np.argmax(fine))
    rel = np.linalg.inv(pose)[:3, :3] @ polished[best][:3, :3]
    moved = np.degrees(np.arccos(np.clip((np.trace(rel) - 1) / 2, -1.0, 1.0)))
    if best == 0 or fine[best] - fine[0] <= margin or moved < min_turn:  # no turn clearly better: ICP's pose stays
        return pose, float(fine[0]), float(coarse[0])
    return polished[best], float(fine[best]), float(coarse[0])
