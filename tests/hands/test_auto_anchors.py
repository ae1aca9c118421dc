"""Automatic anchors (``hands import --auto-anchors``): on the built-in hands the derived pads lie on the distal
links' palm side and the flexion signs agree with the hand-written specs; suspicious inputs are reported."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adfg_warp.cli import main
from adfg_warp.hands.auto_anchors import Derivation, derive_sets
from adfg_warp.hands.host_kinematics import cast_rays, link_sdf
from adfg_warp.hands.importer import import_hand
from adfg_warp.hands.spec import load_hand_spec, spec_from_dict, spec_to_dict


def _surface_distance(spec, link: str, xyz) -> float:
    """Unsigned distance [m] of a link-frame point to the surface of the union of the link's primitives (a point
    inside the link on an overlapped primitive's face is not on the surface)."""
    return abs(float(link_sdf(spec, spec.link_names.index(link), np.asarray(xyz, np.float64)[None])[0]))


@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_derived_pads_and_flexion_agree_with_the_hand_written_spec(hand):
    spec = load_hand_spec(hand)
    sets, warnings = derive_sets(spec)
    assert warnings == []
    written = {f.name: f for f in spec.functional}
    for name, f in sets["functional"].items():
        ref = written[name]
        assert f["fa"]["link"] == ref.fa.link  # the distal (pad) link of that finger
        assert np.dot(f["fa"]["dir"], ref.fa.normal) > 0.95, name  # the same (palm) side of the link
        assert np.linalg.norm(np.subtract(f["fa"]["xyz"], ref.fa.xyz)) < 0.006, name
        for p in f["anchors"]:
            assert p["link"] == ref.fa.link and _surface_distance(spec, p["link"], p["xyz"]) < 1e-4
        assert [g["name"] for g in f["gf"]] == [g.name for g in ref.gf]
    ours, theirs = sets["flexion"], dict(spec.flexion)
    assert ours == theirs  # Shadow's little-finger metacarpal cup (LFJ5) is left out, as hand-written
    assert 0.4 <= sets["synthesis"]["init"]["axes_flex"] <= 0.7
    derived = spec_from_dict({**spec_to_dict(spec), **sets}, source=f"{hand}+auto")
    assert derived.synthesis == sets["synthesis"]


@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_derived_contacts_and_grasp_anchors_sit_where_the_hand_written_ones_do(hand):
    spec = load_hand_spec(hand)
    sets, _ = derive_sets(spec)
    written = {}
    for c in spec.contacts:
        written.setdefault(c.link, []).append(c)
    for c in sets["contacts"]:
        assert _surface_distance(spec, c["link"], c["xyz"]) < 1e-4, c
        if c["link"] in written:  # the same side of the link (palm side; the thumb's towards the fingers)
            assert max(np.dot(c["normal"], w.normal) for w in written[c["link"]]) > 0.95, c
    assert set(written) <= {c["link"] for c in sets["contacts"]}
    for a in sets["anchors"]["grasp"]:
        assert _surface_distance(spec, a["link"], a["xyz"]) < 1e-4, a
    # the palm grid: centred on the palm's main face like the hand-written one (within 3 mm)
    ours = np.mean([a["xyz"] for a in sets["anchors"]["grasp"] if a["link"] == spec.root], axis=0)
    theirs = np.mean([a.xyz for a in spec.anchor_grasp if a.link == spec.root], axis=0)
    assert np.linalg.norm(ours - theirs) < 0.003, (ours, theirs)


def test_shadow_phalanx_grasp_anchors_are_the_hand_written_ones():
    spec = load_hand_spec("shadow")
    sets, _ = derive_sets(spec)

    def by_link(points):
        out: dict[str, list] = {}
        for link, xyz in points:
            if link != spec.root:
                out.setdefault(link, []).append(np.asarray(xyz))
        return out

    ours = by_link((a["link"], a["xyz"]) for a in sets["anchors"]["grasp"])
    theirs = by_link((a.link, a.xyz) for a in spec.anchor_grasp)
    assert set(ours) == set(theirs)
    for link, points in theirs.items():  # two on each 45 mm proximal phalanx, one on the others
        assert len(ours[link]) == len(points), link
        assert max(np.linalg.norm(a - b) for a, b in zip(ours[link], points)) < 0.002, link


@pytest.mark.parametrize("hand", ["shadow", "allegro", "leap"])
def test_pads_face_the_palm_in_the_closed_posture(hand):
    d = Derivation(load_hand_spec(hand))
    rot, pos = d.kin.poses(d.flexed(d.axes_flex))
    palm = np.mean(d.palm_points, axis=0)
    for name, pad in d.pads.items():
        li = pad["link"]
        centre, normal = rot[li] @ pad["centre"] + pos[li], rot[li] @ pad["normal"]
        towards_palm = (palm + d.normal * 0.03) - centre
        assert normal @ towards_palm > 0, name
    assert {f.name for f in d.fingers} >= {"index", "middle", "thumb"}


def test_misplaced_primitive_is_reported():
    data = spec_to_dict(load_hand_spec("allegro"))
    data["links"]["ff_tip"]["collision"][0]["xyz"][1] += 0.018
    _, warnings = derive_sets(spec_from_dict(data, source="moved.yaml"))
    assert len(warnings) == 1 and "'ff_tip'" in warnings[0] and "18.0 mm" in warnings[0]


_MJCF = """<mujoco><compiler angle="radian"/><worldbody><body name="palm">
  <geom type="box" size="0.04 0.01 0.04" mass="0.2"/>
  {fingers}
</body></worldbody></mujoco>"""
_FINGER = """<body name="{n}1" pos="{x} 0 0.04"><joint name="{n}_a" axis="1 0 0" range="-0.2 1.5"/>
  <geom type="capsule" fromto="0 0 0 0 0 0.03" size="0.008" mass="0.02"/>
  <body name="{n}2" pos="0 0 0.03"><joint name="{n}_b" axis="1 0 0" range="-0.1 1.6"/>
    <geom type="capsule" fromto="0 0 0 0 0 0.025" size="0.008" mass="0.01"/></body></body>"""


def _toy_mjcf(tmp_path):
    fingers = "".join(_FINGER.format(n=n, x=x) for n, x in (("f1", 0.03), ("f2", 0.0), ("f3", -0.03)))
    # a thumb: from the side of the palm, pointing sideways (+x); t_a swings it up towards the fingertips (-angle)
    thumb = ('<body name="t1" pos="0.045 -0.015 0" euler="0 1.5708 0"><joint name="t_a" axis="0 1 0" '
             'range="-1.5 0.2"/><geom type="capsule" fromto="0 0 0 0 0 0.03" size="0.009" mass="0.02"/>'
             '<body name="t2" pos="0 0 0.03"><joint name="t_b" axis="1 0 0" range="-0.1 1.4"/>'
             '<geom type="capsule" fromto="0 0 0 0 0 0.025" size="0.009" mass="0.01"/></body></body>')
    path = tmp_path / "toy.xml"
    path.write_text(_MJCF.format(fingers=fingers + thumb))
    return path


_URDF = """<robot name="r">
  <link name="base"><inertial><mass value="0.1"/></inertial>
    <collision><geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>
  <link name="arm"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="tip"><inertial><mass value="0.01"/></inertial>
    <collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  <joint name="bend" type="revolute"><parent link="arm"/><child link="tip"/><origin xyz="0 0 0.03"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1"/></joint>
</robot>"""


def test_import_warns_on_zero_mass_and_missing_limits(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(_URDF)
    warnings: list[str] = []
    import_hand(path, {}, warnings=warnings)
    assert len(warnings) == 2, warnings
    assert "link 'arm' has no mass" in warnings[0] and "joint 'spin'" in warnings[1] and "no limits" in warnings[1]
    clean: list[str] = []
    import_hand(_toy_mjcf(tmp_path), auto_anchors=True, warnings=clean)
    assert clean == []


def test_cli_import_auto_anchors_and_preview(tmp_path, capsys):
    out = tmp_path / "toy.yaml"
    assert main(["hands", "import", str(_toy_mjcf(tmp_path)), "--auto-anchors", "--name", "toy",
                 "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["warnings"] == [] and summary["hand"] == "toy"
    spec = load_hand_spec(out)
    assert dict(spec.flexion) == {"f1_a": 1.0, "f1_b": 1.0, "f2_a": 1.0, "f2_b": 1.0, "f3_a": 1.0, "f3_b": 1.0,
                                  "t_a": -1.0, "t_b": 1.0}
    assert "axes_flex" in spec.synthesis["init"]
    png = tmp_path / "toy.png"
    assert main(["hands", "preview", str(out), "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(png.with_suffix(".usda")))
    pads = UsdGeom.Points(stage.GetPrimAtPath("/preview/closed/pads"))
    assert len(pads.GetPointsAttr().Get()) == sum(len(f.anchors) for f in spec.functional)
    assert main(["hands", "import", str(tmp_path / "toy.xml"), "--out", str(tmp_path / "x.yaml")]) == 2
    assert "--auto-anchors" in capsys.readouterr().err and not (tmp_path / "x.yaml").exists()


def test_leap_closed_posture_pinches_without_th_cmc():
    d = Derivation(load_hand_spec("leap"))
    names = [d.kin.joint[li].name for li in d.thumb.flex]
    assert "th_cmc" not in names and {"th_mcp", "th_ipl"} <= set(names)
    assert d._thumb_gap(d.thumb.flex) < 0.03  # with th_cmc the thumb pad ends in the palm, 86 mm from the index pad
    assert [a["link"] for a in d.sets()["anchors"]["grasp"]] == ["palm"] * 9  # phalanges sit behind the palm plates



def test_functional_weight_follows_the_index_pad_lever():
    """A derived hand whose index pad sits far from its distal joint gets a larger lambda_f, scaled by the lever over
    Shadow's; Shadow keeps the default; the generated leap.yaml carries what the derivation gives."""
    from adfg_warp.config import load_stage_config
    from adfg_warp.hands.auto_pads import PAD_LEVER_REF, pad_lever

    default = float(load_stage_config("synth")["weights"]["lambda_f"])
    shadow = Derivation(load_hand_spec("shadow"))
    index = shadow.finger("index")
    assert abs(pad_lever(shadow, index) - PAD_LEVER_REF) < 5e-4
    assert "weights" not in shadow.sets()["synthesis"]
    spec = load_hand_spec("leap")
    leap = Derivation(spec)
    index = leap.finger("index")
    lever = pad_lever(leap, index)
    assert 0.035 < lever < 0.045  # the pad's distance from if_dip's axis (37.5 mm along the finger)
    assert leap.sets()["synthesis"]["weights"]["lambda_f"] == 74000.0 > default  # 30,000 x 40.5 / 16.4 mm, docs
    assert spec.synthesis == leap.sets()["synthesis"]  # configs/hands/leap.yaml is the importer's output
    allegro = Derivation(load_hand_spec("allegro"))
    assert allegro.sets()["synthesis"]["weights"]["lambda_f"] == 46000.0  # 25.1 mm lever (docs/hands.md)


def test_cast_rays_meet_the_primitive_surface():
    spec = spec_from_dict({"name": "ray", "root": "a", "links": {"a": {"collision": [
        {"type": "capsule", "size": [0.01, 0.02], "xyz": [0.0, 0.0, 0.03], "rpy": [0.0, 1.5707963267948966, 0.0]}]}},
        "joints": []}, source="ray.yaml")
    origins = np.array([[0.005, 0.1, 0.03], [0.0, 0.1, 0.03], [0.05, 0.1, 0.03]])
    hits = cast_rays(spec, 0, origins, np.array([0.0, -1.0, 0.0]))
    np.testing.assert_allclose(hits[0], [0.005, 0.01, 0.03], atol=1e-6)  # on the cylinder, capsule along x
    np.testing.assert_allclose(hits[1], [0.0, 0.01, 0.03], atol=1e-6)
    assert hits[2] is None  # beside the capsule (its cap ends at x = 0.03)
    assert abs(link_sdf(spec, 0, np.array([[0.0, 0.0, 0.05]]))[0] - 0.01) < 1e-12
