"""``adfg-warp hands preview``: a hand at rest and in its closed posture with everything the synthesis reads from its
spec — surface points coloured by link (the collision primitives), grasp anchors, functional pads, contacts, GF
axes, FA directions and one flexion arrow per inward-flexion joint — as a PNG (matplotlib, headless) and a USD stage
(``.usda`` beside it; usdview or any USD viewer opens it).

The closed posture is the one the hand's GF/FA axes are measured in: every flexion joint ``init.axes_flex`` of the
way to its closing limit (``configs/synth.yaml`` with the hand's ``synthesis:`` section merged in).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adfg_warp.hands.host_kinematics import Kinematics, flexed_angles
from adfg_warp.hands.sampling import sample_surface
from adfg_warp.hands.spec_types import HandSpec, LinkPoint

COLOURS = {"grasp anchors": "#1f5fd6", "pads": "#e0301e", "contacts": "#2ca02c", "gf": "#ff8c00",
           "fa": "#9b30d9", "flexion": "#111111"}


def _closed_fraction(spec: HandSpec) -> float:
    from adfg_warp.config import load_stage_config
    from adfg_warp.synthesis.pipeline import config_for_hand

    return float(config_for_hand(load_stage_config("synth"), spec)["init"]["axes_flex"])


def posed_layers(spec: HandSpec, angles: dict[str, float], seed: int = 0) -> dict[str, np.ndarray]:
    """World (root-frame) geometry of one posture: ``surface [P, 3]`` and ``surface_link [P]``, point sets
    ``grasp anchors``, ``pads``, ``contacts`` ``[N, 3]``, and segments ``gf``, ``fa``, ``flexion`` ``[N, 2, 3]``."""
    kin = Kinematics(spec)
    rot, pos = kin.poses(angles)

    def world(p: LinkPoint) -> np.ndarray:
        li = kin.index[p.link]
        return rot[li] @ np.asarray(p.xyz) + pos[li]

    def direction(p: LinkPoint) -> np.ndarray:
        return rot[kin.index[p.link]] @ np.asarray(p.normal)

    link, local, _ = sample_surface(spec, seed=seed)
    out = {"surface": np.einsum("nij,nj->ni", rot[link], local) + pos[link], "surface_link": link}
    out["grasp anchors"] = np.array([world(p) for p in spec.anchor_grasp]).reshape(-1, 3)
    out["pads"] = np.array([world(p) for f in spec.functional for p in f.anchors]).reshape(-1, 3)
    out["contacts"] = np.array([world(p) for p in spec.contacts]).reshape(-1, 3)
    out["gf"] = np.array([[world(g.start), world(g.end)] for f in spec.functional for g in f.gf]).reshape(-1, 2, 3)
    out["fa"] = np.array([[world(f.fa), world(f.fa) + 0.02 * direction(f.fa)] for f in spec.functional])
    arrows = []
    for name, sign in spec.flexion:
        child = next(j.child for j in spec.joints if j.name == name)
        li = kin.index[child]
        axis = rot[li] @ np.asarray(spec.joint(name).axis)
        tips = [kin.index[c] for c in kin.subtree(child)]
        reach = pos[tips].mean(0) - pos[li]
        motion = sign * np.cross(axis, reach)
        motion /= max(float(np.linalg.norm(motion)), 1e-9)
        arrows.append([pos[li], pos[li] + 0.015 * motion])
    out["flexion"] = np.array(arrows).reshape(-1, 2, 3)
    return out


def _postures(spec: HandSpec) -> list[tuple[str, dict[str, float]]]:
    frac = _closed_fraction(spec)
    kin = Kinematics(spec)
    return [("rest", kin.rest()), (f"closed (axes_flex {frac:g})", flexed_angles(spec, kin.rest(), frac))]


def render_png(spec: HandSpec, out: Path, layers: list[tuple[str, dict]]) -> Path:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(12, 6), dpi=110)
    elev, azim = _view(spec)
    for k, (title, lay) in enumerate(layers):
        ax = fig.add_subplot(1, len(layers), k + 1, projection="3d")
        s = lay["surface"]
        ax.scatter(*s.T, c=lay["surface_link"], cmap="tab20", s=1.5, alpha=0.35, depthshade=False)
        for key, size in (("contacts", 8), ("grasp anchors", 16), ("pads", 14)):  # anchors over the contacts they share
            if len(lay[key]):
                ax.scatter(*lay[key].T, c=COLOURS[key], s=size, label=key, depthshade=False)
        for key in ("gf", "fa", "flexion"):
            for i, (a, b) in enumerate(lay[key]):
                ax.quiver(*a, *(b - a), color=COLOURS[key], arrow_length_ratio=0.25, linewidth=1.2,
                          label=key if i == 0 else None)
        lo, hi = s.min(0), s.max(0)
        centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=elev, azim=azim)
        ax.set_title(f"{spec.name}: {title}")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_zlabel("z")
        if k == 0:
            ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def render_usd(spec: HandSpec, out: Path, layers: list[tuple[str, dict]]) -> Path:
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt

    stage = Usd.Stage.CreateNew(str(out))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, "/preview")
    stage.SetDefaultPrim(root.GetPrim())
    width = float(np.ptp(layers[0][1]["surface"][:, 1])) + 0.05
    for k, (title, lay) in enumerate(layers):
        name = "rest" if k == 0 else "closed"
        xf = UsdGeom.Xform.Define(stage, f"/preview/{name}")
        xf.AddTranslateOp().Set(Gf.Vec3d(0.0, k * width, 0.0))
        xf.GetPrim().SetMetadata("comment", title)
        sets = {"surface": (lay["surface"], "#a6a6a6", 0.0015)}
        sets.update({key: (lay[key], COLOURS[key], 0.003) for key in ("grasp anchors", "pads", "contacts")})
        for key, (pts, colour, w) in sets.items():
            if not len(pts):
                continue
            prim = UsdGeom.Points.Define(stage, f"/preview/{name}/{key.replace(' ', '_')}")
            prim.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pts.astype(np.float32)))
            prim.CreateWidthsAttr(Vt.FloatArray([w] * len(pts)))
            prim.CreateDisplayColorAttr([Gf.Vec3f(*_rgb(colour))])
        for key in ("gf", "fa", "flexion"):
            seg = lay[key]
            if not len(seg):
                continue
            curves = UsdGeom.BasisCurves.Define(stage, f"/preview/{name}/{key}")
            curves.CreateTypeAttr(UsdGeom.Tokens.linear)
            curves.CreateCurveVertexCountsAttr(Vt.IntArray([2] * len(seg)))
            curves.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(seg.reshape(-1, 3).astype(np.float32)))
            curves.CreateWidthsAttr(Vt.FloatArray([0.001]))
            curves.GetWidthsAttr().SetMetadata("interpolation", UsdGeom.Tokens.constant)
            curves.CreateDisplayColorAttr([Gf.Vec3f(*_rgb(COLOURS[key]))])
    stage.GetRootLayer().customLayerData = {"hand": spec.name, "source": str(Sdf.AssetPath(spec.source).path)}
    stage.GetRootLayer().Save()
    return out


def _view(spec: HandSpec) -> tuple[float, float]:
    """Camera elevation/azimuth [deg] looking at the palm: along the mean normal of the root's contacts, turned a
    little so that the fingers' depth shows."""
    normals = [p.normal for p in spec.contacts if p.link == spec.root]
    n = np.mean(normals, axis=0) if normals else np.array([1.0, 0.0, 0.0])
    n = n / max(float(np.linalg.norm(n)), 1e-9)
    return float(np.degrees(np.arcsin(np.clip(n[2], -1, 1)))) + 15.0, float(np.degrees(np.arctan2(n[1], n[0]))) + 25.0


def _rgb(hex_colour: str) -> tuple[float, float, float]:
    return tuple(int(hex_colour[i:i + 2], 16) / 255.0 for i in (1, 3, 5))


def render_hand_preview(spec: HandSpec, out: str | Path, *, seed: int = 0) -> list[Path]:
    """Write ``out`` (PNG) and ``out`` with suffix ``.usda``: the hand at rest and closed; return both paths."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    layers = [(title, posed_layers(spec, angles, seed)) for title, angles in _postures(spec)]
    return [render_png(spec, out, layers), render_usd(spec, out.with_suffix(".usda"), layers)]
