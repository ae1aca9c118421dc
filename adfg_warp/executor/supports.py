"""What the object stands on: support boxes standing on the table, one or several, in the scene, the segmentation and
the support check alike.

A box is ``(x, y, top, half_u, half_v, yaw)`` [m, rad]: a prism from the table top up to ``top``, centred at
``(x, y)``, ``half_u`` along its own axis ``u = (cos yaw, sin yaw)`` and ``half_v`` across it. Three kinds
(``sim.support``):

- ``post``: one square post under the object's centre of mass (``pedestal``, :func:`post_box`).
- ``two_posts``: two posts under the ends of the object's underside along its long axis, each fitted to the object
  (its top where the object's surface is lowest over it), the centre of mass between them; the part between them
  stays free for fingers (:func:`fitted_supports`).
- ``vblock``: at each end a V-block as boxes: its groove bottom (the end's post) and its two walls, just outside the
  strip the object touches the post with, up to where they meet the object's surface.

A fitted support is built once per object and resting pose in the resting-pose frame (the model's vertices turned
by the resting rotation) and moved with the object's yaw and position (:func:`place`).
"""

from __future__ import annotations

import numpy as np

KINDS = ("post", "two_posts", "vblock")
CONTACT = 0.001
"""Object surface within this of a box's top over its footprint touches it [m] (the stability check)."""
SAMPLES = 6000
"""Surface samples of the object (with its vertices) that the fitted supports are built from."""


def post_box(pedestal) -> tuple[float, ...]:
    """The square post ``(x, y, top, half_width)`` as a box."""
    x, y, top, r = (float(v) for v in pedestal)
    return (x, y, top, r, r, 0.0)


def boxes_of(driver) -> list[tuple[float, ...]]:
    """A driver's support boxes: its ``supports``, or for a driver written before them, its ``pedestal`` post
    (none: the object stands on the table)."""
    boxes = getattr(driver, "supports", None)
    if boxes is not None:
        return [tuple(float(v) for v in b) for b in boxes]
    ped = getattr(driver, "pedestal", None)
    return [] if ped is None else [post_box(ped)]


def _local(points: np.ndarray, box) -> tuple[np.ndarray, np.ndarray]:
    x, y, _, _, _, yaw = box
    dx, dy = points[..., 0] - x, points[..., 1] - y
    c, s = np.cos(yaw), np.sin(yaw)
    return c * dx + s * dy, -s * dx + c * dy


def in_boxes(points: np.ndarray, boxes, margin: float) -> np.ndarray:
    """Points ``[..., 3]`` inside any box grown by ``margin`` [m] (below its top + ``margin``)."""
    points = np.asarray(points, np.float64)
    inside = np.zeros(points.shape[:-1], bool)
    for box in boxes:
        u, v = _local(points, box)
        inside |= (np.abs(u) < box[3] + margin) & (np.abs(v) < box[4] + margin) & (points[..., 2] < box[2] + margin)
    return inside


def box_mesh(boxes, bottom: float) -> tuple[np.ndarray, np.ndarray]:
    """Every box from ``bottom`` to its top as one triangle mesh ``(vertices [8B, 3], faces [12B, 3])``."""
    import trimesh

    unit = trimesh.creation.box(extents=(2.0, 2.0, 1.0))
    V0, F0 = np.asarray(unit.vertices), np.asarray(unit.faces)
    Vs, Fs = [], []
    for k, (x, y, top, hu, hv, yaw) in enumerate(boxes):
        c, s = np.cos(yaw), np.sin(yaw)
        local = V0 * [hu, hv, top - bottom]
        Vs.append(np.stack([x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1],
                            0.5 * (top + bottom) + local[:, 2]], axis=1))
        Fs.append(F0 + 8 * k)
    if not Vs:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    return np.concatenate(Vs), np.concatenate(Fs)


def place(boxes, yaw: float, shift) -> list[tuple[float, ...]]:
    """Boxes of the resting-pose frame turned by ``yaw`` about z and moved by ``shift`` ``(dx, dy, dz)``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return [(float(c * x - s * y + shift[0]), float(s * x + c * y + shift[1]), float(top + shift[2]), float(hu),
             float(hv), float((b_yaw + yaw) % (2 * np.pi))) for x, y, top, hu, hv, b_yaw in boxes]


def surface_points(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The object's vertices and :data:`SAMPLES` area-weighted surface samples (a fixed seed): the surface that the
    fitted supports are fitted to."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    samples, _ = trimesh.sample.sample_surface(mesh, SAMPLES, seed=0)
    return np.concatenate([np.asarray(vertices, np.float64), np.asarray(samples, np.float64)])


def _top_over(P: np.ndarray, box) -> float | None:
    """The lowest surface point over a box's footprint (``None``: no surface over it)."""
    u, v = _local(P, box)
    over = (np.abs(u) <= box[3]) & (np.abs(v) <= box[4])
    return float(P[over, 2].min()) if np.any(over) else None


def stable(P: np.ndarray, boxes, com: np.ndarray, margin: float = 0.001) -> bool:
    """The centre of mass ``com`` over the convex hull of where the surface ``P`` touches the boxes' tops (within
    :data:`CONTACT`), at least ``margin`` inside it: the object stays on them under gravity."""
    from scipy.spatial import ConvexHull, QhullError

    touch = []
    for box in boxes:
        u, v = _local(P, box)
        touch.append(P[(np.abs(u) <= box[3]) & (np.abs(v) <= box[4]) & (P[:, 2] <= box[2] + CONTACT), :2])
    pts = np.concatenate(touch)
    if len(pts) < 3:
        return False
    try:
        hull = ConvexHull(pts)
    except QhullError:  # collinear contacts: no area to stand on
        return False
    return bool(np.all(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2] <= -margin))


def fitted_supports(kind: str, P: np.ndarray, com: np.ndarray, half: float, *, band: float, share: float,
                    lower: float) -> list[tuple[float, ...]] | None:
    """The ``two_posts`` or ``vblock`` boxes for the object's surface ``P`` and centre of mass ``com`` in one
    resting pose (resting-pose frame; the lowest point is the bottom), or ``None`` where its underside is too short
    for two posts or they would not hold it (:func:`stable`).

    The long axis ``u``: across the object's narrowest horizontal width (over 180 directions). The underside: the
    surface within ``band`` of its lowest point; it spans ``[a, b]`` along ``u``. The posts: ``half`` along ``u``
    (the single post's half-width), at ``a + half`` and ``b − half`` (each wholly under the underside), across
    ``u`` centred on the underside's strip over them, ``share`` × half its width (at least ``lower``, at most
    ``half``); each post's top where the surface is lowest over it. A V-block adds per end two walls
    ``lower`` thick, just outside that strip, their tops where they meet the surface."""
    a_dir = np.linspace(0.0, np.pi, 180, endpoint=False)
    proj = P[:, :2] @ np.stack([np.cos(a_dir), np.sin(a_dir)])
    yaw = float(a_dir[int(np.argmin(proj.max(axis=0) - proj.min(axis=0)))] + 0.5 * np.pi)  # across its narrowest
    u, v = np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])
    under = P[P[:, 2] < P[:, 2].min() + band]
    s, w = under[:, :2] @ u, under[:, :2] @ v
    a, b = float(s.min()), float(s.max())
    if b - a < 4 * half:
        return None
    boxes = []
    for centre in (a + half, b - half):
        near = np.abs(s - centre) <= half * (1 + 1e-9)  # the end point itself is in
        strip = w[near]
        mid, width = 0.5 * (strip.max() + strip.min()), 0.5 * (strip.max() - strip.min())
        hv = float(np.clip(share * width, lower, half))
        xy = centre * u + mid * v
        post = (float(xy[0]), float(xy[1]), 0.0, half, hv, yaw)
        top = _top_over(P, post)
        post = post[:2] + (float(under[near, 2].min()) if top is None else top,) + post[3:]
        boxes.append(post)
        if kind == "vblock":
            for side in (-1.0, 1.0):
                wxy = centre * u + (mid + side * (width + lower)) * v
                wall = (float(wxy[0]), float(wxy[1]), 0.0, half, lower, yaw)
                top = _top_over(P, wall)
                boxes.append(wall[:2] + (post[2] if top is None else top,) + wall[3:])
    return boxes if stable(P, boxes, com) else None


def stands(kind: str, vertices: np.ndarray, faces: np.ndarray, com: np.ndarray, rotations, half: float, *,
           band: float, share: float, lower: float) -> list[list[tuple[float, ...]]]:
    """An object's ``two_posts`` or ``vblock`` support in each resting pose (``rotations``; model-frame
    ``vertices``, ``faces`` and centre of mass ``com``), in the resting-pose frame whose origin height is the
    object's lowest point: :func:`fitted_supports`, or where that gives none the single post of half-width
    ``half`` under the centre of mass, its top where the surface is lowest over it."""
    P = surface_points(vertices, faces)
    out = []
    for R in rotations:
        bottom = np.array([0.0, 0.0, (P @ R.T)[:, 2].min()])
        c = R @ np.asarray(com, np.float64) - bottom
        Pr = P @ R.T - bottom
        boxes = fitted_supports(kind, Pr, c, half, band=band, share=share, lower=lower)
        if boxes is None:
            post = (float(c[0]), float(c[1]), 0.0, half, half, 0.0)
            top = _top_over(Pr, post)
            boxes = [post[:2] + (0.0 if top is None else top,) + post[3:]]
        out.append(boxes)
    return out
