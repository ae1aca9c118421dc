"""The pads and the palm patch of an automatic derivation (:class:`adfg_warp.hands.auto_anchors.Derivation`, steps 4
and 5 of its docstring): the functions take the derivation ``d`` (its samples, poses, palm normal, fingers) and return
or set what they derive."""

from __future__ import annotations

import numpy as np

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.host_kinematics import cast_rays
from adfg_warp.hands.sampling import primitive_area

__all__ = ["pad", "pad_direction", "pad_lever", "palm_patch", "on_face", "unit", "functional_weight"]

PAD_COS = 0.8
"""Surface samples whose normal is within acos(0.8) ≈ 37° of the pad direction form the pad."""
PAD_DEPTH = 0.0015
"""The pad is the facing surface within this depth [m] of the link's outermost point along the pad normal."""
PAD_ALONG = 0.6
"""The pad centre sits at this fraction of the pad surface's length towards the fingertip (where the hand-written
Shadow and Allegro pads sit: 0.56-0.62)."""
PAD_SPACING = 0.003
"""Spacing of the 3 × 3 pad-anchor grid [m] along the finger (and across it where the surface stays flat)."""
PAD_SAG = 0.0003
"""Across the finger the grid narrows (in 0.25 mm steps, to 1 mm) until its side points lie within this depth [m] of
the centre (Shadow's 7 mm fingertip: 2 mm, as hand-written)."""
PALM_SPACING = 0.02
"""Spacing of the 3 × 3 palm grid [m] (at most a quarter of the palm face's length; across it, at most half the
knuckle spacing: Shadow 11, Allegro 20 mm as hand-written)."""
GRASP_CENTRE_DEPTH = 0.032
"""Distance of the grasp centre (GF start) in front of the palm face [m] (hand-written: Shadow 29, Allegro 34 mm)."""
PAD_LEVER_REF = 0.0164
"""Distance [m] of Shadow's index pad (derived) from its distal joint's axis, the hand the default energy weights
were tuned on (Allegro 25.1 mm, LEAP 40.5 mm)."""
GRASP_CENTRE_LIFT = 0.2
"""The grasp centre sits this fraction of the way from the palm patch centre towards the finger bases (hand-written:
Shadow 0.21, Allegro 0.22)."""


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1 (a zero vector stays near zero)."""
    return v / max(float(np.linalg.norm(v)), 1e-12)


def _last_flexion(f) -> int:
    """Link index of finger ``f``'s last flexion joint (its last movable joint where it has none)."""
    flex = [li for li in f.joints if li in f.flex]
    return flex[-1] if flex else f.joints[-1]


def pad_direction(d, f) -> tuple[np.ndarray, np.ndarray]:
    """Pad normal and finger direction (joint → the link's largest primitive, normal to the joint axis) of
    ``f`` in its distal link frame."""
    last = _last_flexion(f)
    sign = f.flex.get(last, 1.0)
    r_d = d.rot[f.distal]
    axis = r_d.T @ (d.rot[last] @ np.asarray(d.kin.joint[last].axis))
    joint_in_d = r_d.T @ (d.pos[last] - d.pos[f.distal])
    tip = max(d.spec.links[f.distal].collision, key=lambda p: primitive_area(p.type, p.size))
    along = np.asarray(tip.xyz) - joint_in_d
    along = unit(along - axis * (along @ axis))  # in the joint's plane of motion
    return unit(sign * np.cross(axis, along)), along


def pad(d, f) -> dict:
    """The pad of finger ``f`` (step 4): ``link``, ``centre``, ``normal``, ``along`` and the cast ``anchors`` and
    ``contacts``, all in its distal link frame."""
    u, along = pad_direction(d, f)
    link, local, normal = d.samples
    mine = link == f.distal
    pts, nrm = local[mine], normal[mine]
    facing = nrm @ u > PAD_COS
    if not facing.any():
        raise HandSpecError(f"{d.spec.source}: link {d.spec.links[f.distal].name!r} has no surface facing "
                            "its closing direction; give its pad by hand (functional/anchors)")
    pts = pts[facing]
    front = pts @ u >= (pts @ u).max() - PAD_DEPTH  # the outermost facing surface, not a recessed face behind it
    pts = pts[front]
    across = unit(np.cross(u, along))
    t, w = pts @ along, pts @ across
    centre = (t.min() + PAD_ALONG * np.ptp(t)) * along + 0.5 * (w.min() + w.max()) * across
    height = float((local[mine] @ u).max()) + 0.01  # rays start outside the link and run along -u
    cast = lambda offsets: cast_rays(d.spec, f.distal, centre + offsets + height * u, -u)  # noqa: E731
    hit = cast(np.zeros((1, 3)))[0]
    if hit is None:
        raise HandSpecError(f"{d.spec.source}: link {d.spec.links[f.distal].name!r}: no surface under its "
                            "pad centre; give its pad by hand (functional/anchors)")
    spacing = PAD_SPACING  # across the pad: narrower on a thin, round fingertip (its surface drops away)
    while spacing > 0.0011:
        side = cast(np.array([across, -across]) * spacing)
        if all(s is not None and (hit - s) @ u <= PAD_SAG for s in side):
            break
        spacing -= 0.00025
    grid = np.array([a * along * PAD_SPACING + b * across * spacing for a in (-1, 0, 1) for b in (-1, 0, 1)])
    anchors = [a if a is not None else hit for a in cast(grid)]
    contacts = [c if c is not None else hit for c in cast(np.array([along, -along]) * 0.004)]
    return {"link": f.distal, "centre": hit, "normal": u, "along": along, "anchors": anchors,
            "contacts": contacts}


def palm_patch(d) -> None:
    link, local, normal = d.samples
    rigid = [0] + [li for li in range(1, len(d.spec.links)) if d._rigid_to_root(li)]
    mine = np.isin(link, rigid)
    pts = np.array([d._world(li, p) for li, p in zip(link[mine], local[mine])])
    nrm = np.array([d.rot[li] @ v for li, v in zip(link[mine], normal[mine])])
    facing = nrm @ d.normal > 0.9
    pts = pts[facing]
    front = pts @ d.normal >= (pts @ d.normal).max() - 0.003
    face = pts[front]
    a = face @ d.along
    fingers = [f for f in d.fingers if f is not d.thumb]
    bases = np.array([d.pos[d._phalanges(f)[0]] for f in fingers])  # the knuckles
    largest = max(d.spec.links[0].collision, key=lambda p: primitive_area(p.type, p.size))
    target = (float(np.asarray(largest.xyz) @ d.along), float(np.asarray(largest.xyz) @ d.side))
    top = float((face @ d.normal).max())
    centre = on_face(d, face, target[0] * d.along + target[1] * d.side + top * d.normal)
    spacing = np.diff(np.sort(bases @ d.side))
    sa = min(PALM_SPACING, 0.25 * float(np.ptp(a)))
    sb = min(PALM_SPACING, 0.5 * float(np.median(spacing))) if len(spacing) else sa
    grid = [centre + i * sa * d.along + k * sb * d.side for i in (-1, 0, 1) for k in (-1, 0, 1)]
    d.palm_points = [on_face(d, face, g) for g in grid]
    lift = GRASP_CENTRE_LIFT * float((bases.mean(0) - centre) @ d.along)
    d.grasp_centre = centre + d.normal * GRASP_CENTRE_DEPTH + d.along * lift

def on_face(d, face: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``g`` moved along the palm normal onto the face samples ``face``; the nearest sample where ``g`` lies more
    than 3 mm beside them."""
    near = face[np.argmin(np.linalg.norm(face - g, axis=1))]
    off = (near - g) @ d.normal
    return g + off * d.normal if np.linalg.norm(near - g - off * d.normal) < 0.003 else near


def pad_lever(d, f) -> float:
    """Distance [m] of finger ``f``'s pad centre from the axis of its last flexion joint (the distal joint)."""
    last = _last_flexion(f)
    centre = d.rot[f.distal] @ d.pads[f.name]["centre"] + d.pos[f.distal]
    axis = d.rot[last] @ np.asarray(d.kin.joint[last].axis)
    r = centre - d.pos[last]
    return float(np.linalg.norm(r - axis * (r @ axis)))


def functional_weight(d, default: float) -> float | None:
    """``weights.lambda_f`` for the hand of derivation ``d``: the default scaled by the index pad's lever over
    ``PAD_LEVER_REF`` where that exceeds 1.1 (rounded to 1000), else None (the default stands). A pad far from its
    joint leaves the functional part at a small joint error and the synthesis trades it against the palm: LEAP
    (40.5 mm, 74,000) accepts 57 / 35 of 150 with 90,000 against 41 / 26 with the default (seeds 5 / 11;
    docs/hands.md, "Knobs that matter")."""
    index = d.finger("index")
    ratio = pad_lever(d, index) / PAD_LEVER_REF
    return float(round(default * ratio, -3)) if ratio > 1.1 else None
