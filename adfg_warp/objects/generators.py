"""Procedural object generators: ``generate(category, seed) -> ObjectAsset`` with exact per-face part labels.

Each category has one builder that draws its proportions from a seeded generator and returns named
:class:`~adfg_warp.objects.shapes.Part` s in a *build frame* (metres, z up, x forward: the drill's chuck, the spray
nozzle, the stapler's nose and the pump spout point to +x). The parts are unioned with manifold3d (the result is a
closed 2-manifold), labelled from the boolean's provenance, refined to a near-uniform edge length, clipped in
overall size to the category's scale range and moved into the canonical frame shared with ingestion
(:mod:`adfg_warp.objects.frame`). ``meta["build_to_canonical"]`` keeps the 4×4 transform from the build frame, so
"up" and "forward" of the designed object remain known.

Parts are placed for a functional grasp: the grasping part is sized for a hand (handles 0.09-0.13 m long), and the
functional part lies where the category's functional finger reaches it while palm and other fingers hold the
grasping part (see ``configs/categories/*.yaml`` and docs/objects.md).
"""

from __future__ import annotations

import math

import manifold3d as m3d
import numpy as np

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset, PartLabel, procedural_name
from adfg_warp.objects.categories import CATEGORIES, load_category
from adfg_warp.objects.frame import apply_transform, canonical_transform, mesh_report
from adfg_warp.objects.shapes import (
    Part,
    assemble,
    capsule_hull,
    loft,
    rotation_matrix,
    rounded_box,
    superellipse,
    transformed,
)

__all__ = ["CATEGORIES", "GENERATOR_VERSION", "generate"]

GENERATOR_VERSION = 1
"""Bumped whenever a builder changes, so stored procedural assets can say which geometry they hold."""

_SEG = 48
"""Points per loft section / segments per circle."""
_REFINE_FACES = 3000
"""Long edges are split down to the edge of an equilateral tiling of the surface with this many faces."""

Y = np.array([0.0, 1.0, 0.0])


class _Draw:
    """Seeded parameter draws that record every value under its name (stored in ``meta["params"]``)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.values: dict[str, float | int | str | bool] = {}

    def uniform(self, name: str, low: float, high: float) -> float:
        value = float(self.rng.uniform(low, high))
        self.values[name] = round(value, 6)
        return value

    def choice(self, name: str, options: tuple[str, ...], weights: tuple[float, ...]) -> str:
        p = np.asarray(weights, dtype=np.float64)
        value = options[int(self.rng.choice(len(options), p=p / p.sum()))]
        self.values[name] = value
        return value

    def flag(self, name: str, probability: float) -> bool:
        value = bool(self.rng.uniform() < probability)
        self.values[name] = value
        return value


def _cylinder_x(radius_low: float, radius_high: float, length: float, x0: float, y: float, z: float,
                *, segments: int = _SEG) -> m3d.Manifold:
    """Cylinder (or cone) along +x from ``x0`` to ``x0 + length`` through (y, z)."""
    cyl = m3d.Manifold.cylinder(length, radius_low, radius_high, segments)
    return transformed(cyl, rotation_matrix(Y, math.pi / 2), (x0, y, z))


def _section(draw: _Draw, prefix: str, depth: tuple[float, float],
             width: tuple[float, float]) -> tuple[float, float, float]:
    """Bottle cross-section: (half depth along x, half width along y, superellipse exponent)."""
    kind = draw.choice(f"{prefix}_section", ("round", "oval", "flat"), (0.45, 0.3, 0.25))
    if kind == "round":
        r = draw.uniform(f"{prefix}_radius", *depth)
        return r, r, 2.0
    a = draw.uniform(f"{prefix}_half_depth", depth[0] * 0.75, depth[1] * 0.8)
    b = draw.uniform(f"{prefix}_half_width", max(width[0], a * 1.2), max(width[1], a * 1.3))
    n = 2.0 if kind == "oval" else draw.uniform(f"{prefix}_exponent", 3.0, 5.5)
    return a, b, n


def _bottle_body(draw: _Draw, prefix: str, a: float, b: float, n: float, height: float) -> list[m3d.Manifold]:
    """Bottle body from z=0 to ``height`` with a bevelled base and an optional waist (two unioned lofts)."""
    bevel = draw.uniform(f"{prefix}_base_bevel", 0.002, min(0.008, 0.3 * min(a, b)))
    ring = lambda s, t: superellipse(a * s, b * t, n, _SEG)  # noqa: E731
    base = [(ring(1 - bevel / a, 1 - bevel / b), 0.0), (ring(1 - 0.3 * bevel / a, 1 - 0.3 * bevel / b), 0.3 * bevel),
            (ring(1, 1), bevel)]
    if draw.flag(f"{prefix}_waist", 0.4):
        w = draw.uniform(f"{prefix}_waist_scale", 0.84, 0.95)
        zw = draw.uniform(f"{prefix}_waist_height", 0.35, 0.6) * height
        lower = loft(base + [(ring(w, w), zw)])
        upper = loft([(ring(0.99 * w, 0.99 * w), zw - 2e-3), (ring(1, 1), zw + 0.45 * (height - zw)),
                      (ring(1, 1), height)])
        return [lower, upper]
    return [loft(base + [(ring(1, 1), height)])]


def _shoulder(a: float, b: float, n: float, z0: float, rise: float, neck_radius: float,
              roundness: float) -> m3d.Manifold:
    """Convex shoulder from the body section at ``z0`` up to a circle of ``neck_radius`` at ``z0 + rise``."""
    sections = [(superellipse(0.99 * a, 0.99 * b, n, _SEG), z0 - 2e-3)]
    for t in (0.35, 0.7):
        s = 1.0 - (1.0 - neck_radius / max(a, b)) * t ** (1.0 + roundness)
        sections.append((superellipse(max(a * s, neck_radius), max(b * s, neck_radius), n, _SEG), z0 + rise * t))
    sections.append((superellipse(0.96 * neck_radius, 0.96 * neck_radius, 2.0, _SEG), z0 + rise))
    return loft(sections)


def _drill(draw: _Draw) -> list[Part]:
    length = draw.uniform("body_length", 0.13, 0.21)
    radius = draw.uniform("body_radius", 0.026, 0.038)
    half_width = radius * draw.uniform("body_width_ratio", 0.8, 1.0)
    front = draw.uniform("body_front_ratio", 0.6, 0.88)
    n_body = draw.uniform("body_exponent", 2.0, 3.6)
    rear_bevel = draw.uniform("body_rear_bevel", 0.008, 0.022)
    sec = lambda s: superellipse(half_width * s, radius * s, n_body, _SEG)  # noqa: E731
    body = loft([(sec(0.55), -length / 2), (sec(0.9), -length / 2 + 0.4 * rear_bevel),
                 (sec(1.0), -length / 2 + rear_bevel),
                 (sec(draw.uniform("body_mid_ratio", 0.95, 1.05)), 0.0), (sec(front), length / 2 - 0.008),
                 (sec(front * 0.85), length / 2)], axis="x")
    parts = [Part("body", body)]
    # Chuck and bit on the front.
    if draw.flag("chuck", 0.92):
        rc = radius * front * draw.uniform("chuck_radius_ratio", 0.4, 0.6)
        lc = draw.uniform("chuck_length", 0.025, 0.055)
        parts.append(Part("chuck", _cylinder_x(rc, rc * draw.uniform("chuck_taper", 0.6, 0.9), lc,
                                               length / 2 - 0.004, 0, 0)))
        if draw.flag("bit", 0.35):
            parts.append(Part("bit", _cylinder_x(0.003, 0.003, draw.uniform("bit_length", 0.02, 0.05),
                                                 length / 2 + lc - 0.003, 0, 0, segments=12)))
    # Handle: a tilted convex loft hanging from the body; its top sits inside the body.
    handle_len = draw.uniform("handle_length", 0.09, 0.13)
    x_handle = draw.uniform("handle_position", -0.3, 0.05) * length
    tilt = math.radians(draw.uniform("handle_tilt_deg", 3.0, 25.0))
    hd = draw.uniform("handle_depth", 0.034, 0.05) / 2
    hw = draw.uniform("handle_width", 0.026, 0.036) / 2
    n_handle = draw.uniform("handle_exponent", 2.0, 3.6)
    swell = draw.uniform("handle_swell", 1.0, 1.12)
    taper = draw.uniform("handle_taper", 0.85, 1.08)
    hsec = lambda s: superellipse(hd * s, hw * s, n_handle, _SEG)  # noqa: E731
    handle_local = loft([(hsec(1.0), 0.5 * radius), (hsec(1.0), -0.25 * handle_len), (hsec(swell), -0.55 * handle_len),
                         (hsec(taper), -handle_len)])
    rot = rotation_matrix(Y, tilt)
    origin = np.array([x_handle, 0.0, -0.75 * radius])
    if draw.flag("finger_grooves", 0.4):
        r_groove = draw.uniform("groove_radius", 0.007, 0.01)
        for z in (-0.5, -0.68, -0.86):
            cut = transformed(m3d.Manifold.cylinder(4 * hw, r_groove, r_groove, 24, center=True),
                              rotation_matrix(np.array([1.0, 0, 0]), math.pi / 2),
                              (hd * swell + 0.6 * r_groove, 0, z * handle_len))
            handle_local = handle_local - cut
    parts.append(Part("handle", transformed(handle_local, rot, origin), PartLabel.GRASP))
    # Trigger: on the handle front, just below the body; the finger pulls its front face backwards.
    gap = draw.uniform("trigger_gap", 0.002, 0.01)
    th = draw.uniform("trigger_height", 0.018, 0.03)
    tp = draw.uniform("trigger_protrusion", 0.01, 0.02)
    tw = min(draw.uniform("trigger_width", 0.012, 0.02), 1.6 * hw)
    curve = draw.uniform("trigger_curve", 0.0, 0.006)
    n_trig = draw.uniform("trigger_exponent", 2.5, 5.0)
    z_top = -0.25 * radius - gap
    trig_local = loft([(superellipse(tp / 2 + 0.004, tw / 2, n_trig, 32) + [hd + tp / 2 - 0.004, 0], z_top),
                       (superellipse(0.9 * (tp / 2 + 0.004), 0.9 * tw / 2, n_trig, 32)
                        + [hd + tp / 2 - 0.004 + curve, 0], z_top - th)])
    parts.append(Part("trigger", transformed(trig_local, rot, origin), PartLabel.FUNCTIONAL,
                      press_dir=rot @ np.array([1.0, 0, 0]), press_cos=0.5))
    # Forward/reverse switch through the body above the trigger.
    if draw.flag("switch", 0.5):
        rs = draw.uniform("switch_radius", 0.004, 0.006)
        sw = m3d.Manifold.cylinder(2 * (half_width * 0.8 + 0.003), rs, rs, 24, center=True)
        pos = origin + rot @ np.array([hd * 0.6, 0, 0.1 * radius])
        parts.append(Part("switch", transformed(sw, rotation_matrix(np.array([1.0, 0, 0]), math.pi / 2), pos)))
    # Battery pack (or a flared foot) under the handle, kept level.
    bottom = origin + rot @ np.array([0.0, 0.0, -handle_len])
    if draw.flag("battery", 0.75):
        size = (draw.uniform("battery_length", 0.07, 0.1), draw.uniform("battery_width", 0.05, 0.075),
                draw.uniform("battery_height", 0.022, 0.04))
        pack = rounded_box(size, draw.uniform("battery_round", 0.003, 0.008))
        parts.append(Part("battery", pack.translate((bottom[0] + draw.uniform("battery_offset", 0.0, 0.015), 0.0,
                                                     bottom[2] - size[2] / 2 + 0.006))))
    else:
        size = (2 * hd * draw.uniform("foot_ratio", 1.2, 1.6), 2 * hw * 1.25, 0.014)
        parts.append(Part("foot", rounded_box(size, 0.004).translate((bottom[0], 0.0, bottom[2] - 0.004))))
    return parts


def _flashlight(draw: _Draw) -> list[Part]:
    r = draw.uniform("body_radius", 0.011, 0.02)
    lb = draw.uniform("body_length", 0.07, 0.17)
    shape = draw.choice("body_section", ("round", "hexagon", "octagon"), (0.6, 0.2, 0.2))
    segments = {"round": _SEG, "hexagon": 6, "octagon": 8}[shape]
    r_poly = r / math.cos(math.pi / segments) if segments < _SEG else r  # keep the inscribed radius r
    parts = [Part("body", m3d.Manifold.cylinder(lb, r_poly, r_poly, segments).translate((0, 0, -lb / 2)),
                  PartLabel.GRASP)]
    if draw.flag("grip_rings", 0.35):
        count = int(draw.rng.integers(2, 6))
        draw.values["grip_ring_count"] = count
        for z in np.linspace(-0.35 * lb, 0.1 * lb, count):
            grip = m3d.Manifold.cylinder(0.003, r * 1.05, r * 1.05, _SEG).translate((0, 0, float(z)))
            parts.append(Part("body", grip, PartLabel.GRASP))
    # Head: cone out to the bezel, optional lens recess.
    rh = r * draw.uniform("head_ratio", 1.0, 1.7)
    cone = draw.uniform("head_cone_length", 0.005, 0.03)
    bezel = draw.uniform("bezel_length", 0.008, 0.025)
    z0 = lb / 2 - 0.002
    profile = np.array([[0, z0], [r * 0.98, z0], [rh, z0 + cone], [rh, z0 + cone + bezel - 0.0015],
                        [rh - 0.0015, z0 + cone + bezel], [0, z0 + cone + bezel]])
    head = m3d.Manifold.revolve(m3d.CrossSection([profile[:, [0, 1]]]), _SEG)
    if draw.flag("lens_recess", 0.7):
        depth = draw.uniform("lens_depth", 0.001, 0.003)
        recess = m3d.Manifold.cylinder(depth + 0.001, rh * 0.8, rh * 0.8, _SEG)
        head = head - recess.translate((0, 0, z0 + cone + bezel - depth))
    parts.append(Part("head", head))
    # Tail cap.
    rt = r * draw.uniform("tail_ratio", 1.0, 1.12)
    lt = draw.uniform("tail_length", 0.008, 0.025)
    tail = m3d.Manifold.revolve(m3d.CrossSection([np.array([[0, -lb / 2 - lt], [rt - 0.0015, -lb / 2 - lt],
                                                            [rt, -lb / 2 - lt + 0.0015], [rt, -lb / 2 + 0.002],
                                                            [0, -lb / 2 + 0.002]])]), _SEG)
    parts.append(Part("tail", tail))
    # Side switch below the head on +x; optional rubber boot around it.
    zb = lb / 2 - draw.uniform("button_offset", 0.012, 0.035)
    rb = draw.uniform("button_radius", 0.0035, 0.007)
    hb = draw.uniform("button_height", 0.0015, 0.004)
    if draw.flag("boot", 0.5):
        boot = rounded_box((0.006, 2.6 * rb, 3.4 * rb), 0.0015)
        parts.append(Part("boot", boot.translate((r - 0.002, 0, zb))))
        hb += 0.001
    button = _cylinder_x(rb, rb * draw.uniform("button_taper", 0.8, 1.0), hb + 0.003, r - 0.003, 0, zb, segments=32)
    parts.append(Part("button", button, PartLabel.FUNCTIONAL, press_dir=np.array([1.0, 0, 0]), press_cos=0.7))
    if draw.flag("clip", 0.4):
        lc = draw.uniform("clip_length", 0.035, 0.06)
        z1 = -lb / 2 + 0.004
        clip = capsule_hull(np.array([[-r - 0.0018, -0.003, z1], [-r - 0.0018, 0.003, z1],
                                      [-r - 0.0026, -0.003, z1 + lc], [-r - 0.0026, 0.003, z1 + lc]]),
                            0.0012, segments=12)
        mount = rounded_box((0.006, 0.008, 0.008), 0.001).translate((-r - 0.0005, 0, z1))
        parts.extend([Part("clip", clip), Part("clip", mount)])
    return parts


def _stapler(draw: _Draw) -> list[Part]:
    lb = draw.uniform("base_length", 0.10, 0.19)
    wb = draw.uniform("base_width", 0.032, 0.05)
    hb = draw.uniform("base_height", 0.010, 0.018)
    n_plan = draw.uniform("base_plan_exponent", 3.0, 8.0)
    bev = draw.uniform("base_bevel", 0.0015, 0.004)
    plan = lambda d: superellipse(lb / 2 - d, wb / 2 - d, n_plan, 64)  # noqa: E731
    base = loft([(plan(bev), 0.0), (plan(0.25 * bev), 0.35 * bev), (plan(0.0), bev), (plan(0.0), hb - bev),
                 (plan(0.25 * bev), hb - 0.35 * bev), (plan(bev), hb)])
    parts = [Part("base", base, PartLabel.GRASP)]
    if draw.flag("anvil", 0.6):
        anvil = rounded_box((draw.uniform("anvil_length", 0.018, 0.03), wb * 0.45, 0.003), 0.0008)
        parts.append(Part("anvil", anvil.translate((lb / 2 - 0.025, 0, hb))))
    # Top arm hinged at the rear, its front opened by a small angle.
    la = lb * draw.uniform("arm_length_ratio", 0.85, 1.0)
    wa = wb * draw.uniform("arm_width_ratio", 0.65, 0.95)
    ha = draw.uniform("arm_height", 0.018, 0.032)
    gap = draw.uniform("arm_gap", 0.004, 0.012)
    n_arm = draw.uniform("arm_exponent", 2.5, 6.0)
    nose = draw.uniform("arm_nose_ratio", 0.55, 1.0)
    x0 = -lb / 2 + 0.002
    asec = lambda sy, sz: superellipse(wa / 2 * sy, ha / 2 * sz, n_arm, _SEG) + [0, ha / 2 * sz]  # noqa: E731
    arm = loft([(asec(0.9, 0.9), x0), (asec(1.0, 1.0), x0 + 0.012), (asec(1.0, 1.0), x0 + 0.6 * la),
                (asec(0.96, nose), x0 + la - 0.008), (asec(0.8, 0.6 * nose), x0 + la)], axis="x")
    # Press pad on the arm top near the front: flat, at least tp above the arm, reaching 6 mm into it.
    lp = la * draw.uniform("pad_length_ratio", 0.2, 0.3)
    wp_ = wa * draw.uniform("pad_width_ratio", 0.5, 0.8)
    tp = draw.uniform("pad_thickness", 0.0015, 0.003)
    xp = x0 + la * (1.0 - draw.uniform("pad_front_margin_ratio", 0.06, 0.15)) - lp / 2
    profile_x = [x0, x0 + 0.012, x0 + 0.6 * la, x0 + la - 0.008, x0 + la]
    profile_top = [0.9 * ha, ha, ha, nose * ha, 0.6 * nose * ha]
    arm_top = np.interp([xp - lp / 2, xp + lp / 2], profile_x, profile_top)
    n_pad = draw.uniform("pad_exponent", 2.5, 6.0)
    pad = loft([(superellipse(lp / 2, wp_ / 2, n_pad, 40) + [xp, 0], arm_top.min() - 0.006),
                (superellipse(lp / 2, wp_ / 2, n_pad, 40) + [xp, 0], arm_top.max() + tp - 0.0008),
                (superellipse(lp / 2 - 0.0008, wp_ / 2 - 0.0008, n_pad, 40) + [xp, 0], arm_top.max() + tp)])
    opening = math.radians(draw.uniform("arm_opening_deg", 0.0, 5.0))
    rot = rotation_matrix(Y, -opening)  # front (+x) rises
    hinge_pt = np.array([x0, 0.0, hb + gap])
    shift = hinge_pt - rot @ np.array([x0, 0.0, 0.0])
    parts.append(Part("arm", transformed(arm, rot, shift)))
    parts.append(Part("pad", transformed(pad, rot, shift), PartLabel.FUNCTIONAL, press_dir=rot @ np.array([0, 0, 1.0]),
                      press_cos=0.7))
    # Hinge block joining base and arm at the rear.
    lh = draw.uniform("hinge_length", 0.015, 0.03)
    hinge = rounded_box((lh, wa * 0.9, gap + 0.5 * ha + 0.004), 0.002)
    parts.append(Part("hinge", hinge.translate((x0 + lh / 2 + 0.001, 0, hb + (gap + 0.5 * ha) / 2))))
    return parts


def _spray_bottle(draw: _Draw) -> list[Part]:
    hb = draw.uniform("body_height", 0.10, 0.19)
    a, b, n = _section(draw, "body", (0.028, 0.045), (0.035, 0.05))
    parts = [Part("body", solid) for solid in _bottle_body(draw, "body", a, b, n, hb)]
    rn = draw.uniform("neck_radius", 0.011, 0.015)
    sh = draw.uniform("shoulder_height", 0.015, 0.04)
    parts.append(Part("body", _shoulder(a, b, n, hb, sh, rn, draw.uniform("shoulder_roundness", 0.0, 1.5))))
    z = hb + sh - 0.002
    hn = draw.uniform("neck_height", 0.008, 0.02)
    rc = rn * draw.uniform("collar_ratio", 1.15, 1.45)
    hc = draw.uniform("collar_height", 0.012, 0.02)
    grasp = "neck_and_shroud"
    parts.append(Part(grasp, m3d.Manifold.cylinder(hn + 0.003, rn, rn, _SEG).translate((0, 0, z)), PartLabel.GRASP))
    z += hn
    parts.append(Part(grasp, m3d.Manifold.cylinder(hc, rc, rc, _SEG).translate((0, 0, z)), PartLabel.GRASP))
    z += hc - 0.003
    # Shroud: convex head leaning forward over the trigger.
    hs = draw.uniform("shroud_height", 0.035, 0.06)
    sa = draw.uniform("shroud_half_depth", 0.018, 0.026)
    sb = min(draw.uniform("shroud_half_width", 0.014, 0.02), sa * 1.1)
    lean = draw.uniform("shroud_lean", 0.008, 0.025)
    grow = draw.uniform("shroud_top_growth", 1.1, 1.5)
    n_s = draw.uniform("shroud_exponent", 2.2, 4.0)
    shroud = loft([(superellipse(sa, sb, n_s, _SEG), z),
                   (superellipse(sa * (1 + grow) / 2, sb, n_s, _SEG) + [lean / 2, 0], z + 0.6 * hs),
                   (superellipse(sa * grow, sb * 0.95, n_s, _SEG) + [lean, 0], z + hs - 0.004),
                   (superellipse(sa * grow - 0.004, sb * 0.95 - 0.004, n_s, _SEG) + [lean, 0], z + hs)])
    parts.append(Part(grasp, shroud, PartLabel.GRASP))
    # Nozzle at the top front.
    rz = draw.uniform("nozzle_radius", 0.005, 0.008)
    z_noz = z + hs - rz - draw.uniform("nozzle_drop", 0.002, 0.008)
    x_front = lean + sa * grow
    ln = draw.uniform("nozzle_length", 0.012, 0.025)
    parts.append(Part("nozzle", _cylinder_x(rz, rz * draw.uniform("nozzle_taper", 0.75, 1.0), ln + 0.006,
                                            x_front - 0.006, 0, z_noz)))
    if draw.flag("nozzle_cap", 0.5):
        cap = rounded_box((0.008, 2.6 * rz, 2.6 * rz), 0.0015)
        parts.append(Part("nozzle", cap.translate((x_front + ln, 0, z_noz))))
    # Trigger below the nozzle, in front of the shroud, opening downwards.
    tt = draw.uniform("trigger_thickness", 0.006, 0.01)
    wt = draw.uniform("trigger_width", 0.01, 0.018)
    z_top = z_noz - rz - 0.002
    room = z_top - (hb + sh) - 0.006
    lt = min(draw.uniform("trigger_length", 0.03, 0.05), room)
    if lt < 0.015:
        raise AssetError("spray bottle trigger has no room under the nozzle; report this seed")
    x_shroud_top = lean * (z_top - z) / hs + sa * (1 + (grow - 1) * (z_top - z) / hs)  # shroud front at z_top (approx.)
    spread = draw.uniform("trigger_gap", 0.008, 0.02)
    n_t = draw.uniform("trigger_exponent", 2.5, 5.0)
    trigger = loft([(superellipse(tt / 2 + 0.004, wt / 2, n_t, 32) + [x_shroud_top + tt / 2 - 0.003, 0], z_top),
                    (superellipse(tt / 2, wt / 2 * 0.9, n_t, 32) + [x_shroud_top + spread + tt / 2, 0], z_top - lt)])
    parts.append(Part("trigger", trigger, PartLabel.FUNCTIONAL, press_dir=np.array([1.0, 0, 0]), press_cos=0.5))
    return parts


def _lotion_bottle(draw: _Draw) -> list[Part]:
    hb = draw.uniform("body_height", 0.08, 0.17)
    a, b, n = _section(draw, "body", (0.025, 0.04), (0.03, 0.048))
    parts = [Part("body", solid, PartLabel.GRASP) for solid in _bottle_body(draw, "body", a, b, n, hb)]
    rc = draw.uniform("collar_radius", 0.012, 0.019)
    sh = draw.uniform("shoulder_height", 0.01, 0.035)
    parts.append(Part("shoulder", _shoulder(a, b, n, hb, sh, rc, draw.uniform("shoulder_roundness", 0.0, 1.5))))
    z = hb + sh - 0.002
    hc = draw.uniform("collar_height", 0.01, 0.02)
    collar = m3d.Manifold.revolve(m3d.CrossSection([np.array([[0, z], [rc, z], [rc, z + hc - 0.0015],
                                                              [rc - 0.0015, z + hc], [0, z + hc]])]), _SEG)
    parts.append(Part("collar", collar))
    z += hc - 0.002
    rs = draw.uniform("stem_radius", 0.0035, 0.006)
    hs = draw.uniform("stem_height", 0.008, 0.03)
    parts.append(Part("stem", m3d.Manifold.cylinder(hs + 0.004, rs, rs, 32).translate((0, 0, z))))
    if draw.flag("lock_ring", 0.3):
        parts.append(Part("stem", m3d.Manifold.cylinder(0.003, rs * 1.6, rs * 1.6, 32).translate((0, 0, z + 0.0035))))
    z += hs
    # Pump head: flat or domed actuator; the finger presses its top.
    rh = draw.uniform("head_radius", 0.011, 0.018)
    hh = draw.uniform("head_height", 0.01, 0.02)
    dome = draw.uniform("head_dome", 0.0, 0.004)
    ry = rh * draw.uniform("head_aspect", 0.8, 1.0)
    n_h = draw.uniform("head_exponent", 2.0, 4.0)
    head = loft([(superellipse(rh, ry, n_h, _SEG), z), (superellipse(rh, ry, n_h, _SEG), z + hh - dome - 0.001),
                 (superellipse(rh * 0.9, ry * 0.9, n_h, _SEG), z + hh - 0.4 * dome),
                 (superellipse(rh * 0.6, ry * 0.6, n_h, _SEG), z + hh)])
    parts.append(Part("pump_head", head, PartLabel.FUNCTIONAL, press_dir=np.array([0, 0, 1.0]),
                      press_cos=math.cos(math.radians(50))))
    # Spout to +x, tilted down a little.
    rsp = draw.uniform("spout_radius", 0.0025, 0.0045)
    lsp = draw.uniform("spout_length", 0.015, 0.035)
    droop = math.radians(draw.uniform("spout_droop_deg", 0.0, 15.0))
    zsp = z + min(0.5 * hh, hh - dome - rsp - 0.0015)
    spout = m3d.Manifold.cylinder(lsp + rh * 0.5, rsp, rsp, 24)
    spout = transformed(spout, rotation_matrix(Y, math.pi / 2 + droop), (rh * 0.5, 0, zsp))
    parts.append(Part("spout", spout))
    if draw.flag("spout_tip", 0.4):
        tip = (rh * 0.5 + (lsp + rh * 0.5) * math.cos(droop), zsp - (lsp + rh * 0.5) * math.sin(droop))
        spout_tip = m3d.Manifold.cylinder(0.008, rsp, rsp, 24).translate((tip[0] - rsp * 0.5, 0, tip[1] - 0.008))
        parts.append(Part("spout", spout_tip))
    return parts


_BUILDERS = {
    "drill": _drill,
    "flashlight": _flashlight,
    "stapler": _stapler,
    "spray_bottle": _spray_bottle,
    "lotion_bottle": _lotion_bottle,
}


def generate(category: str, seed: int) -> ObjectAsset:
    """A procedural object of ``category`` for ``seed``, labelled per face, in the canonical frame [m].

    Same (category, seed), same mesh. The largest extent lies in the category's scale range (an object whose drawn
    proportions fall outside is scaled uniformly to the nearest bound; ``meta["natural_extent"]`` keeps the drawn
    size). Raises :class:`AssetError` for an unknown category or a negative / non-integer seed.
    """
    spec = load_category(category)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise AssetError(f"generate({category!r}, seed={seed!r}): seed must be a non-negative integer")
    draw = _Draw(np.random.default_rng([int(seed), CATEGORIES.index(category)]))
    parts = _BUILDERS[category](draw)
    unknown = {p.name for p in parts} - set(spec.part_names)
    if unknown:
        raise AssetError(f"generator {category!r} made parts {sorted(unknown)} missing from "
                         f"configs/categories/{category}.yaml")
    vertices, faces, labels, face_part = assemble(parts, refine_faces=_REFINE_FACES)
    to_canonical = canonical_transform(vertices, faces)
    vertices = apply_transform(vertices, to_canonical)
    natural = float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
    target = min(max(natural, spec.scale_low), spec.scale_high)
    factor = target / natural
    vertices = vertices * factor
    face_low, face_high = spec.generate_face_count
    if not face_low <= len(faces) <= face_high:
        raise AssetError(f"{category} seed {seed}: {len(faces)} faces outside generate.face_count "
                         f"{spec.generate_face_count}")
    names = [p.name for p in parts]
    part_faces: dict[str, int] = {}
    for index, name in enumerate(names):
        part_faces[name] = part_faces.get(name, 0) + int(np.sum(face_part == index))
    build_to_canonical = to_canonical.copy()
    build_to_canonical[:3, :] *= factor
    meta = {
        "generator_version": GENERATOR_VERSION,
        "params": draw.values,
        "natural_extent": natural,
        "size_factor": factor,
        "build_to_canonical": build_to_canonical.tolist(),
        "part_face_count": part_faces,
        "label_face_count": {label.name: int(np.sum(labels == label)) for label in PartLabel},
        "mesh": mesh_report(vertices, faces),
    }
    return ObjectAsset(name=procedural_name(category, seed), category=category, vertices=vertices, faces=faces,
                       face_labels=labels, source="procedural", seed=int(seed), meta=meta)
