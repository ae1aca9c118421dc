"""Derive a hand's named sets (anchors, pads, GF/FA axes, contacts, flexion, ignore pairs) from its kinematics and
collision primitives — what ``adfg-warp hands import --auto-anchors`` writes (docs/hands.md, "Automatic anchors").

The derivation, all on the host in float64 in the root (wrist) frame:

1. **Finger chains**: every root → leaf path with at least two movable joints; its *distal link* is the deepest
   link with collision primitives.
2. **Palm normal** ``n``: each finger joint moves its chain's tip with velocity ``axis × (tip − joint)``; the joints
   whose range extends further one way (``|upper|`` vs ``|lower|``) vote with that velocity, the dominant direction is
   ``n``. A joint is an *inward-flexion* joint when its tip velocity lies within ``FLEX_COS`` of ``±n`` (abduction
   joints move the tip sideways); its sign is the one that moves the tip along ``n``.
3. **Thumb**: the chain whose rest direction (first joint → tip) differs most from the others'; its flexion joints
   move its tip along ``n`` (opposition) or towards the index tip (pinch); a joint whose axis runs through the tip
   at rest (a roll) counts by its range's asymmetry. The other chains are named index, middle, ring, little from
   the thumb's side. Joints with less than ``MIN_FLEX_RANGE`` of range never count.
4. **Pads**: on each distal link, the outermost surface facing the closing direction of its last flexion joint
   (``sign · axis × finger direction`` in the link frame, the finger direction running from the joint to the link's
   largest primitive) — the side that faces the palm in a closed posture. Its centre sits ``PAD_ALONG`` of the way
   along that surface towards the tip, midway across; the nine anchors (3 × 3, ``PAD_SPACING`` along the finger,
   narrower across on a thin round tip: ``PAD_SAG``) and the two pad contacts are rays cast onto the primitives, so
   they lie exactly on the surface. FA: the centre, pushing along the pad normal.
5. **Phalanges and contacts**: a finger's phalanges are its links from the child of its third-last flexion joint on
   (a metacarpal or base before them is none); each carries one contact, the ray hit on its largest primitive from
   the direction in which the next flexion joint below it (the last above, for the distal link) moves the tip.
   A finger (not the thumb) flexes with its last ``FINGER_FLEX_JOINTS`` flexion joints only.
   **Palm patch** (A_H_G and the palm contacts): a 3 × 3 grid (``PALM_SPACING``; across at most half the knuckle
   spacing) on the root link's face pointing along ``n``, centred on its largest primitive; the *grasp centre*
   (GF start) lies ``GRASP_CENTRE_DEPTH`` in front of the patch, ``GRASP_CENTRE_LIFT`` of the way towards the
   knuckles. Grasp anchors off the palm: on the phalanges of every finger but the index, cast like the contacts,
   one per ``WRAP_SPACING`` along the largest primitive (the pad centre for a distal link; not the thumb's distal
   link), where they lie level with the palm face (``WRAP_DEPTH``) within ``WRAP_REACH`` of the knuckle.
6. **Postures** (``synthesis.init``): the closed posture the GF/FA axes are measured in (``axes_flex``) is the
   smallest flexion fraction at which the index pad normal has turned ``CLOSED_PAD_ANGLE`` (it faces back, as on a
   pulled trigger); the pre-grasp (``flex``) the one at which it has turned ``PREGRASP_PAD_ANGLE``.
7. **Self-collision ignore pairs**: non-adjacent links whose primitives interpenetrate at rest, plus the file's own
   contact exclusions between links at most two joints apart.
8. **Functional weight** (``synthesis.weights.lambda_f``, only where it differs from the default): the default times
   the index pad's lever over Shadow's (``auto_pads.functional_weight``).

Warnings name suspicious inputs: primitives far from where the same primitive sits on the sibling fingers, and the
importer adds zero-mass links and joints without limits. The pads and the palm patch (with their ``PAD_*``,
``PALM_SPACING`` and ``GRASP_CENTRE_*`` constants) are in :mod:`adfg_warp.hands.auto_pads`.
"""

from __future__ import annotations

import numpy as np

from adfg_warp.config import load_stage_config
from adfg_warp.errors import HandSpecError
from adfg_warp.hands.auto_pads import functional_weight, pad, palm_patch
from adfg_warp.hands.auto_pads import unit as _unit
from adfg_warp.hands.host_kinematics import Kinematics, cast_rays, flexed_angles, self_collision_pairs
from adfg_warp.hands.sampling import primitive_area, sample_surface
from adfg_warp.hands.spec_types import HandSpec
from adfg_warp.rotations import quat_to_matrix

__all__ = ["Derivation", "derive_sets"]

FLEX_COS = 0.7
"""A finger joint flexes when its tip velocity is within acos(0.7) ≈ 46° of the palm normal."""
THUMB_FLEX_COS = 0.5
"""A thumb joint flexes when it moves the thumb tip within 60° of the direction to the index tip."""
FINGER_FLEX_JOINTS = 3
"""A finger (not the thumb) flexes with its last three flexion joints (knuckle, middle, distal); one before them,
Shadow's little-finger metacarpal cup, is left out (as hand-written: with it the pre-grasp curls the little finger
into the palm; measured in docs/hands.md)."""
PINCH_GAIN = 0.5
"""A thumb flexion joint is left out when the thumb pad then closes to under half its distance from the index pad
(the closed posture should pinch)."""
MIN_FLEX_RANGE = 0.5
"""Joints with less range than this [rad] are not used for flexion."""
WRAP_REACH = 0.088
"""Phalanges farther than this [m] from the knuckle carry no grasp anchors: about half the circumference of a
28 mm handle, where a wrapping finger leaves the grasping part (Shadow: all three, pad 86 mm; Allegro: the inner two,
its distal phalanx 101 mm)."""
WRAP_SPACING = 0.02
"""A phalanx carries one grasp anchor per this length [m] of its largest primitive, evenly spread (at least one):
Shadow's 45 mm proximal phalanges two, at 15 and 30 mm, its 25 mm middle ones one, as hand-written; Allegro's 54 mm
proximal two (hand-written 15 and 40 mm), its 38 mm medial one."""
WRAP_DEPTH = 0.005
"""Phalanges whose palm side lies deeper than this [m] behind (or above) the palm face at rest carry no grasp
anchors: they do not reach the handle the palm touches (LEAP's phalanges sit 7 mm behind its palm plates)."""
FA_FIRST = ("index",)
"""Functional fingers whose grasps the synthesis aligns by FA first (``init.fa_first``): an index pad far from its
joint (LEAP: 37 mm) tilts 30-65° off a trigger face when GF is aligned exactly, and the optimizer does not lay it
flat (docs/hands.md, "Knobs that matter")."""
CLOSED_PAD_ANGLE = np.pi - 0.1
"""Closed posture (``init.axes_flex``): the index pad normal has turned this far [rad] from its rest direction, so
that it faces back along it, towards the wrist, as on a pulled trigger (Shadow 0.65, the tuned default; Allegro 0.64,
LEAP 0.49 of the flexion ranges). Measured on Shadow: 0.65 accepts 28 of 150 where 0.58 (2.7 rad) accepts 21."""
PREGRASP_PAD_ANGLE = 1.4
"""Pre-grasp (``init.flex``): the index pad normal has turned this far [rad], the fingers half curled (0.3 of the
ranges on Shadow and Allegro; less on a hand with larger ranges such as LEAP)."""
SIBLING_TOLERANCE = 0.005
"""A primitive farther than this [m] from the same primitive on the sibling fingers is reported."""
SAMPLE_DENSITY = 3.0e5
"""Surface samples per m² used for pads and the palm patch."""


def _num(x: float) -> float:
    """A coordinate as written: 6 decimals, below 0.1 mm / 1e-4 snapped to 0 (residue of the derivation's float
    arithmetic, e.g. a pad 2e-06 m off a symmetry plane; the YAML then says 0). Readers of dataset attributes no
    longer need it: ``spec.spec_from_attrs`` reads their JSON as JSON."""
    return 0.0 if abs(x) < 1e-4 else round(float(x), 6)


class _Finger:
    def __init__(self, links: list[int], distal: int, joints: list[int]):
        self.links, self.distal, self.joints = links, distal, joints  # joints: link indices with a movable joint
        self.name = ""
        self.flex: dict[int, float] = {}  # link index of the joint → sign


def _fingers(kin: Kinematics) -> list[_Finger]:
    spec = kin.spec
    children = {j.parent for j in spec.joints}
    out = []
    for link in spec.links:
        if link.name in children:
            continue
        path = kin.chain(link.name)
        movable = [li for li in path if kin.joint[li].movable and kin.joint[li].mimic is None]
        with_geometry = [li for li in path if spec.links[li].collision]
        if len(movable) >= 2 and with_geometry:
            out.append(_Finger(path, with_geometry[-1], movable))
    return out


def _prim_axis(prim) -> tuple[np.ndarray, float]:
    """A primitive's long axis (link frame, unit) and its length [m]: a capsule's segment, a box's longest side, a
    sphere's diameter (along its local z)."""
    rot = quat_to_matrix(prim.quat)
    if prim.type == "box":
        k = int(np.argmax(prim.size[:3]))
        return rot[:, k], 2.0 * float(prim.size[k])
    return rot[:, 2], 2.0 * float(prim.size[1] if prim.type == "capsule" else prim.size[0])


def _geometry_centre(spec: HandSpec, li: int) -> np.ndarray:
    """Mean primitive origin of link ``li`` in its own frame."""
    return np.mean([np.asarray(p.xyz) for p in spec.links[li].collision], axis=0)


class Derivation:
    """Everything derived for one spec; :meth:`sets` gives the YAML mapping, ``warnings`` what looked wrong."""

    def __init__(self, spec: HandSpec, *, file_excludes: tuple[tuple[str, str], ...] = (), seed: int = 0):
        self.spec, self.kin = spec, Kinematics(spec)
        self.warnings: list[str] = []
        self.rest = self.kin.rest()
        self.rot, self.pos = self.kin.poses(self.rest)
        self.fingers = _fingers(self.kin)
        if len(self.fingers) < 2:
            raise HandSpecError(f"{spec.source}: found {len(self.fingers)} finger chain(s) (root-to-leaf paths with "
                                "two or more movable joints and collision geometry); a hand needs a thumb and a finger")
        self.samples = sample_surface(spec, point_density=SAMPLE_DENSITY, seed=seed)
        self._tips = {id(f): self._world(f.distal, _geometry_centre(spec, f.distal)) for f in self.fingers}
        self._palm_normal()
        self._thumb()
        self._name_fingers()
        self._thumb_flexion()
        self.pads = {f.name: pad(self, f) for f in self.fingers}
        palm_patch(self)
        self.axes_flex = self._pad_turn_fraction(CLOSED_PAD_ANGLE)
        self.flex = self._pad_turn_fraction(PREGRASP_PAD_ANGLE)
        self._pinch()
        self.ignore = self_collision_pairs(spec, self.kin, self.rot, self.pos, file_excludes)
        self._sibling_check()

    # -- geometry helpers -------------------------------------------------------------------------------------
    def _world(self, li: int, local: np.ndarray, rot=None, pos=None) -> np.ndarray:
        rot = self.rot if rot is None else rot
        pos = self.pos if pos is None else pos
        return rot[li] @ local + pos[li]

    def _tip_velocity(self, li_joint: int, tip: np.ndarray) -> np.ndarray:
        """Tip velocity per unit positive angle of the joint whose child is ``li_joint`` (at rest)."""
        j = self.kin.joint[li_joint]
        axis = self.rot[li_joint] @ np.asarray(j.axis)
        if j.type == "prismatic":
            return axis
        return np.cross(axis, tip - self.pos[li_joint])

    # -- steps ------------------------------------------------------------------------------------------------
    def _palm_normal(self) -> None:
        votes = []
        for f in self.fingers:
            tip = self._tips[id(f)]
            for li in f.joints:
                j = self.kin.joint[li]
                v = self._tip_velocity(li, tip)
                if np.linalg.norm(v) > 1e-6 and abs(j.upper) != abs(j.lower):
                    votes.append(_unit(v) * (1.0 if abs(j.upper) > abs(j.lower) else -1.0))
        votes = np.asarray(votes)
        n = _unit(votes.sum(0))
        for _ in range(3):  # refine on the joints that agree with the current estimate
            n = _unit(votes[votes @ n > FLEX_COS].sum(0))
        self.normal = n

    def _thumb(self) -> None:
        dirs = np.array([_unit(self._tips[id(f)] - self.pos[f.joints[0]]) for f in self.fingers])
        spread = [np.mean([np.arccos(np.clip(d @ e, -1, 1)) for e in np.delete(dirs, i, 0)])
                  for i, d in enumerate(dirs)]
        self.thumb = self.fingers[int(np.argmax(spread))]
        others = [f for f in self.fingers if f is not self.thumb]
        self.along = _unit(np.mean([dirs[self.fingers.index(f)] for f in others], axis=0))  # finger direction
        self.along = _unit(self.along - self.normal * (self.along @ self.normal))
        for f in others:
            tip = self._tips[id(f)]
            for li in f.joints:
                v = self._tip_velocity(li, tip)
                c = float(_unit(v) @ self.normal) if np.linalg.norm(v) > 1e-6 else 0.0
                j = self.kin.joint[li]
                if abs(c) > FLEX_COS and j.upper - j.lower >= MIN_FLEX_RANGE:
                    f.flex[li] = float(np.sign(c))
            for li in sorted(f.flex, key=f.links.index)[:-FINGER_FLEX_JOINTS]:  # a metacarpal cup before them
                del f.flex[li]
        # the finger direction again, from the knuckles (a splayed metacarpal, Shadow's little finger, tilts it)
        knuckles = [_unit(self._tips[id(f)] - self.pos[self._phalanges(f)[0]]) for f in others]
        self.along = _unit(np.mean(knuckles, axis=0))
        self.along = _unit(self.along - self.normal * (self.along @ self.normal))

    def _name_fingers(self) -> None:
        others = [f for f in self.fingers if f is not self.thumb]
        side = _unit(np.cross(self.normal, self.along))
        base = {id(f): float(self.pos[f.joints[0]] @ side) for f in others}
        thumb_side = float(self.pos[self.thumb.joints[0]] @ side) > np.mean(list(base.values()))
        others.sort(key=lambda f: -base[id(f)] if thumb_side else base[id(f)])
        names = ["index", "middle", "ring", "little"]
        for i, f in enumerate(others):
            f.name = names[i] if i < len(names) else f"finger{i}"
        self.thumb.name = "thumb"
        self.side = side if thumb_side else -side  # points from the little finger towards the thumb/index side

    def _thumb_flexion(self) -> None:
        """A thumb joint flexes when it moves the tip along the palm normal (opposition) or towards the index tip
        (closing the pinch); a joint whose axis runs through the tip at rest (a roll) counts by its range's
        asymmetry."""
        tip = self._tips[id(self.thumb)]
        index = next(f for f in self.fingers if f is not self.thumb and f.name == "index")
        to_index = _unit(self._tips[id(index)] - tip)
        for li in self.thumb.joints:
            j = self.kin.joint[li]
            if j.upper - j.lower < MIN_FLEX_RANGE:
                continue
            v = self._tip_velocity(li, tip)
            if np.linalg.norm(v) < 0.01:  # a roll at rest
                if max(abs(j.upper), abs(j.lower)) > 2.0 * min(abs(j.upper), abs(j.lower)):
                    self.thumb.flex[li] = 1.0 if abs(j.upper) > abs(j.lower) else -1.0
                continue
            v = _unit(v)
            if abs(v @ self.normal) > FLEX_COS:
                self.thumb.flex[li] = float(np.sign(v @ self.normal))
            elif abs(v @ to_index) > THUMB_FLEX_COS:
                self.thumb.flex[li] = float(np.sign(v @ to_index))

    def _rigid_to_root(self, li: int) -> bool:
        while li > 0:
            if self.kin.joint[li].movable:
                return False
            li = self.kin.parent[li]
        return True

    def finger(self, name: str) -> _Finger:
        """The finger named ``name`` (``thumb``, ``index``, ...; named by ``_name_fingers``)."""
        return next(f for f in self.fingers if f.name == name)

    def _pad_turn_fraction(self, angle: float) -> float:
        """The smallest flexion fraction (0.01 steps) at which the index pad normal has turned ``angle`` [rad]; the
        one at which it has turned the most where it never turns that far."""
        index = self.finger("index")
        u = self.pads["index"]["normal"]
        start = self.rot[index.distal] @ u
        fracs = np.round(np.arange(0.05, 0.951, 0.01), 2)
        turned = []
        for frac in fracs:
            rot, _ = self.kin.poses(self.flexed(frac))
            turned.append(np.arccos(np.clip((rot[index.distal] @ u) @ start, -1, 1)))
            if turned[-1] >= angle:
                return float(frac)
        return float(fracs[int(np.argmax(turned))])

    def _thumb_gap(self, flex: dict[int, float]) -> float:
        """Thumb pad to index pad [m] in the closed posture with ``flex`` as the thumb's flexion joints."""
        kept, self.thumb.flex = self.thumb.flex, flex
        rot, pos = self.kin.poses(self.flexed(self.axes_flex))
        self.thumb.flex = kept
        index = self.finger("index")
        ends = [rot[f.distal] @ self.pads[f.name]["centre"] + pos[f.distal] for f in (self.thumb, index)]
        return float(np.linalg.norm(ends[0] - ends[1]))

    def _pinch(self) -> None:
        """Leave out thumb flexion joints, the most effective first, while each brings the thumb pad in the closed
        posture to less than ``PINCH_GAIN`` of its distance from the index pad (LEAP's ``th_cmc`` swings the thumb
        into the palm: 86 → 22 mm; Shadow and Allegro keep all theirs)."""
        while len(self.thumb.flex) > 2:
            trials = [{k: v for k, v in self.thumb.flex.items() if k != li} for li in self.thumb.flex]
            best = min(trials, key=self._thumb_gap)
            if self._thumb_gap(best) >= PINCH_GAIN * self._thumb_gap(self.thumb.flex):
                return
            self.thumb.flex = best

    def flexed(self, frac: float) -> dict[str, float]:
        """Joint angles with every derived flexion joint ``frac`` of the way from rest to its closing limit."""
        return flexed_angles(self.spec, self.rest, frac, self.flexion())

    def flexion(self) -> list[tuple[str, float]]:
        out = []
        for f in self.fingers:
            out += [(self.kin.joint[li].name, s) for li, s in sorted(f.flex.items())]
        order = {n: i for i, n in enumerate(self.spec.dof_names)}
        return sorted(dict(out).items(), key=lambda kv: order[kv[0]])

    def _sibling_check(self) -> None:
        others = [f for f in self.fingers if f is not self.thumb]
        depth = min(len(f.links) for f in others)
        for k in range(depth):
            links = [self.spec.links[f.links[-depth + k]] for f in others]
            shapes = {tuple((p.type, tuple(np.round(p.size, 4))) for p in link.collision) for link in links}
            if len(shapes) != 1 or not links[0].collision:
                continue
            xyz = np.array([[p.xyz for p in link.collision] for link in links])  # [fingers, prims, 3]
            median = np.median(xyz, axis=0)
            for fi, link in enumerate(links):
                for pi, off in enumerate(np.linalg.norm(xyz[fi] - median, axis=1)):
                    if off > SIBLING_TOLERANCE:
                        peers = ", ".join(x.name for x in links if x is not link)
                        self.warnings.append(
                            f"link {link.name!r}: collision[{pi}] sits {off * 1e3:.1f} mm from where the same "
                            f"primitive sits on {peers}; check the file (a misplaced fingertip?)")

    # -- output -----------------------------------------------------------------------------------------------
    def _point(self, li: int, world: np.ndarray | None = None, local: np.ndarray | None = None) -> dict:
        if local is None:
            local = self.rot[li].T @ (world - self.pos[li])
        return {"link": self.spec.links[li].name, "xyz": [_num(c) for c in local]}

    def _side_point(self, f: _Finger, li: int, count: int = 1) -> tuple[list[dict], list[float]] | None:
        """Palm-side surface points of link ``li`` of finger ``f`` and their normal (link frame): the direction in
        which the next flexion joint below the link (the last one above it for the distal link) moves the fingertip,
        cast onto the link's largest primitive at its centre (``count`` 1) or at ``count`` points evenly along its
        axis (a capsule's segment, a box's longest side)."""
        if not self.spec.links[li].collision:
            return None
        k = f.links.index(li)
        below = [x for x in f.joints if x in f.flex and f.links.index(x) > k]
        above = [x for x in f.joints if x in f.flex and f.links.index(x) <= k]
        if not below and not above:
            return None
        j = below[0] if below else above[-1]
        v = self._tip_velocity(j, self._tips[id(f)])
        if np.linalg.norm(v) < 1e-6:
            return None
        u = self.rot[li].T @ _unit(f.flex[j] * v)  # where that joint moves the fingertip
        prim = max(self.spec.links[li].collision, key=lambda p: primitive_area(p.type, p.size))
        axis, length = _prim_axis(prim)
        offsets = [((i + 1) / (count + 1) - 0.5) * length for i in range(count)]
        link, local, _ = self.samples
        height = float((local[link == li] @ u).max()) + 0.01
        origins = np.array([np.asarray(prim.xyz) + t * axis + height * u for t in offsets])
        hits = [h for h in cast_rays(self.spec, li, origins, -u) if h is not None]
        if not hits:
            return None
        return [self._point(li, local=h) for h in hits], [_num(c) for c in u]

    def _phalanges(self, f: _Finger) -> list[int]:
        """The links of finger ``f`` from the child of its third-last flexion joint on (proximal, middle, distal
        phalanx; a metacarpal or base link before them is not one)."""
        flex = [li for li in f.joints if li in f.flex]
        first = f.links.index(flex[-3] if len(flex) >= 3 else flex[0]) if flex else len(f.links) - 1
        return f.links[first:]

    def _wrapping(self, f: _Finger, pad_centre: dict) -> list[dict]:
        """Grasp anchors off the palm on finger ``f`` (not the index): on the palm side of each phalanx that is level
        with the palm face at rest (within ``WRAP_DEPTH`` of its plane) and within ``WRAP_REACH`` of the knuckle, one
        per ``WRAP_SPACING`` of its largest primitive's length (at least one); the pad centre stands for a distal
        link; never the thumb's distal link."""
        if f.name == "index":
            return []
        knuckle = self.pos[self._phalanges(f)[0]]
        face = float(np.mean(self.palm_points, axis=0) @ self.normal)
        out = []
        for li in self._phalanges(f):
            if li == f.distal:
                continue
            prim = max(self.spec.links[li].collision, key=lambda p: primitive_area(p.type, p.size), default=None)
            count = max(1, int(_prim_axis(prim)[1] // WRAP_SPACING)) if prim is not None else 1
            side = self._side_point(f, li, count)
            out += [(li, p) for p in side[0]] if side is not None else []
        if f is not self.thumb:
            out.append((f.distal, pad_centre))
        world = [(self._world(li, np.asarray(p["xyz"])), p) for li, p in out]
        return [p for w, p in world if np.linalg.norm(w - knuckle) <= WRAP_REACH and abs(w @ self.normal - face)
                <= WRAP_DEPTH]

    def sets(self) -> dict:
        """The named sets as the hand-spec YAML keys (``anchors``, ``functional``, ``contacts``, ``flexion``,
        ``collision_ignore``) plus ``synthesis: {init: {flex, axes_flex, fa_first}}`` and, for a pad far from its
        joint, ``weights: {lambda_f}`` (:func:`adfg_warp.hands.auto_pads.functional_weight`)."""
        root = 0
        palm = [self._point(root, world=p) for p in self.palm_points]
        n_root = [_num(c) for c in self.normal]
        grasp = list(palm)
        contacts = [{**p, "normal": n_root} for p in palm]
        functional_names = ("index", "middle", "thumb")
        pad_point = {}
        functional = {}
        for f in self.fingers:
            pad = self.pads[f.name]
            link = f.distal
            centre = self._point(link, local=pad["centre"])
            pad_point[f.name] = centre
            sides = [self._side_point(f, li) for li in self._phalanges(f) if li != link]
            contacts += [{**side[0][0], "normal": side[1]} for side in sides if side is not None]
            grasp += self._wrapping(f, centre)
            normal = [_num(c) for c in pad["normal"]]
            contacts += [{**self._point(link, local=p), "normal": normal} for p in pad["contacts"]]
        start = self._point(root, world=self.grasp_centre)
        for name in functional_names:
            f = next(x for x in self.fingers if x.name == name)
            pad = self.pads[name]
            gf = [{"name": name if name != "thumb" else "thumb_palm", "from": start, "to": pad_point[name]}]
            if name == "thumb":
                gf += [{"name": f"thumb_{o}", "from": pad_point[o], "to": pad_point[name]} for o in ("index", "middle")]
            functional[name] = {
                "anchors": [self._point(f.distal, local=p) for p in pad["anchors"]], "gf": gf,
                "fa": {**pad_point[name], "dir": [_num(c) for c in pad["normal"]]}}
        synthesis = {"init": {"flex": self.flex, "axes_flex": self.axes_flex, "fa_first": list(FA_FIRST)}}
        lambda_f = functional_weight(self, float(load_stage_config("synth")["weights"]["lambda_f"]))
        if lambda_f is not None:
            synthesis["weights"] = {"lambda_f": lambda_f}
        return {"collision_ignore": self.ignore, "anchors": {"grasp": grasp}, "functional": functional,
                "contacts": contacts, "flexion": dict(self.flexion()), "synthesis": synthesis}


def derive_sets(spec: HandSpec, *, file_excludes: tuple[tuple[str, str], ...] = (),
                seed: int = 0) -> tuple[dict, list[str]]:
    """The named sets of ``spec`` derived from its kinematics and primitives (see the module docstring) and the
    warnings about suspicious inputs."""
    d = Derivation(spec, file_excludes=file_excludes, seed=seed)
    return d.sets(), d.warnings
