"""URDF/MJCF importer: the gymnasium-robotics Shadow MJCF imports to the built-in kinematics; URDF round trips;
meshes give capsules and surface samples; bad files raise HandSpecError naming file and element."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import yaml
from hands_helpers import SHARED_VENDOR, gym_hand_dir, random_q, reference_fk, shadow_gym_joint

from adfg_warp.config import config_path
from adfg_warp.errors import HandSpecError
from adfg_warp.hands import layout
from adfg_warp.hands.export import to_mjcf, to_urdf
from adfg_warp.hands.importer import fit_capsule, import_hand
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.sampling import primitive_sdf
from adfg_warp.rotations import quat_to_matrix

ANCHORS = config_path("hands", "shadow_gym_anchors.yaml")


def _same_fk(spec_a, spec_b, rename, seed):
    """Reference FK of two specs at the same joint angles (``rename`` maps spec_a dof names to spec_b's)."""
    q_a = random_q(spec_a, 8, seed=seed)
    q_b = q_a[:, :layout.q_width(spec_b.dof_count)].copy()
    for i, name in enumerate(spec_a.dof_names):
        layout.joints(q_b)[:, spec_b.dof_names.index(rename(name))] = layout.joints(q_a)[:, i]
    pa, ra = reference_fk(spec_a, q_a)
    pb, rb = reference_fk(spec_b, q_b)
    order = [spec_b.link_names.index(n) for n in spec_a.link_names]
    return (pa, ra), (pb[:, order], rb[:, order])


def test_gym_shadow_mjcf_imports_to_builtin_kinematics(shadow_spec):
    spec = import_hand(gym_hand_dir() / "reach.xml", ANCHORS)
    assert spec.root == "palm" and spec.dof_count == 22 and set(spec.link_names) == set(shadow_spec.link_names)
    (pa, ra), (pb, rb) = _same_fk(shadow_spec, spec, lambda n: shadow_gym_joint(n)[len("robot0:"):], seed=61)
    np.testing.assert_allclose(pb, pa, atol=1e-6)
    np.testing.assert_allclose(rb, ra, atol=1e-6)
    for name in shadow_spec.link_names:
        ours, theirs = shadow_spec.link(name).collision, spec.link(name).collision
        assert len(ours) == len(theirs), name
        for a, b in zip(ours, theirs):
            assert a.type == b.type and np.allclose(a.size, b.size) and np.allclose(a.xyz, b.xyz, atol=1e-9), name
    assert spec.contacts == shadow_spec.contacts and spec.functional == shadow_spec.functional
    for a, b in zip(shadow_spec.joints, spec.joints):
        if a.movable:
            assert (b.lower, b.upper) == pytest.approx((a.lower, a.upper)), a.name


def test_mesh_surface_sampling_from_mjcf():
    data = yaml.safe_load(ANCHORS.read_text())
    data["importer"]["surface"] = "mesh"
    data["importer"]["mesh_points_per_link"] = 40
    spec = import_hand(gym_hand_dir() / "reach.xml", data, seed=2)
    assert len(spec.link("ffdistal").surface_points) == 40
    model = HandModel.from_spec(spec, "cpu")
    # mesh-sampled links contribute exactly their samples; points of ffdistal lie near its collision capsule
    li = spec.link_names.index("ffdistal")
    local = model.host["surface_local"][model.host["surface_link"] == li]
    assert local.shape == (40, 3)
    cap = spec.link("ffdistal").collision[0]
    d = primitive_sdf(cap.type, cap.size, (local - np.asarray(cap.xyz)) @ quat_to_matrix(cap.quat))
    assert np.abs(d).max() < 0.006
    again = import_hand(gym_hand_dir() / "reach.xml", data, seed=2)
    assert again.link("ffdistal").surface_points == spec.link("ffdistal").surface_points


def test_urdf_round_trip(tmp_path, allegro_spec):
    path = tmp_path / "allegro.urdf"
    path.write_text(to_urdf(allegro_spec))
    sets = yaml.safe_load(config_path("hands", "allegro.yaml").read_text())
    anchors = {k: sets[k] for k in ("anchors", "functional", "contacts", "flexion")}
    spec = import_hand(path, anchors)
    assert spec.dof_names == allegro_spec.dof_names
    (pa, ra), (pb, rb) = _same_fk(allegro_spec, spec, lambda n: n, seed=62)
    np.testing.assert_allclose(pb, pa, atol=1e-6)
    np.testing.assert_allclose(rb, ra, atol=1e-6)
    capsules = sum(p.type == "capsule" for l in allegro_spec.links for p in l.collision)
    # URDF has no capsule: each becomes a cylinder-length capsule plus two end spheres
    assert sum(len(l.collision) for l in spec.links) == sum(len(l.collision) for l in allegro_spec.links) + 2 * capsules


def test_mjcf_round_trip_with_mimic(tmp_path):
    from test_fk import _toy_spec

    toy = _toy_spec()
    path = tmp_path / "toy.xml"
    path.write_text(to_mjcf(toy, free_root=True))
    spec = import_hand(path, {"root": "base"})
    assert spec.joint("bend").mimic == toy.joint("bend").mimic
    (pa, ra), (pb, rb) = _same_fk(toy, spec, lambda n: n, seed=63)
    np.testing.assert_allclose(pb, pa, atol=1e-6)


def _mesh_urdf(tmp_path, mesh_name="finger.stl", joint_type="revolute"):
    box = trimesh.creation.box(extents=(0.02, 0.02, 0.06))
    box.apply_translation((0, 0, 0.03))
    box.export(tmp_path / "finger.stl")
    text = f"""<robot name="m">
  <link name="base"><collision><geometry><box size="0.04 0.04 0.02"/></geometry></collision></link>
  <link name="finger"><collision><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><mesh filename="package://m/{mesh_name}"/></geometry></collision></link>
  <joint name="j" type="{joint_type}"><parent link="base"/><child link="finger"/><origin xyz="0 0 0.01"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
</robot>"""
    path = tmp_path / "m.urdf"
    path.write_text(text)
    return path


def test_urdf_mesh_becomes_enclosing_capsule_and_surface(tmp_path):
    path = _mesh_urdf(tmp_path)
    spec = import_hand(path, {"importer": {"surface": "mesh", "mesh_points_per_link": 30},
                              "contacts": [{"link": "finger", "xyz": [0, 0, 0.06], "normal": [0, 0, 1]}]})
    cap = spec.link("finger").collision[0]
    assert cap.type == "capsule"
    verts = trimesh.load(tmp_path / "finger.stl").vertices + [0, 0, 0.01]
    d = primitive_sdf("capsule", cap.size, (verts - np.asarray(cap.xyz)) @ quat_to_matrix(cap.quat))
    assert d.max() < 1e-9  # encloses the mesh
    assert cap.size[0] == pytest.approx(np.sqrt(2) * 0.01, rel=1e-6)
    assert len(spec.link("finger").surface_points) == 30


def test_fit_capsule_of_a_sampled_capsule():
    rng = np.random.default_rng(0)
    from adfg_warp.hands.sampling import sample_primitive

    pts, _ = sample_primitive("capsule", (0.01, 0.03, 0), 3000, rng)
    rot = quat_to_matrix((0.2, -0.3, 0.1, 0.9))
    size, xyz, quat = fit_capsule(pts @ rot.T + [0.1, 0.2, 0.3])
    assert size[0] == pytest.approx(0.01, rel=0.02) and size[1] == pytest.approx(0.03, rel=0.05)
    np.testing.assert_allclose(xyz, [0.1, 0.2, 0.3], atol=1e-3)
    assert abs(abs(quat_to_matrix(quat)[:, 2] @ rot[:, 2]) - 1) < 1e-4


@pytest.mark.parametrize("make, pattern", [
    (lambda t: (_mesh_urdf(t, mesh_name="nothere.stl"), {}),
     r"m\.urdf: link 'finger' collision\[0\]: mesh file 'package://m/nothere\.stl' not found"),
    (lambda t: (_mesh_urdf(t, joint_type="floating"), {}), r"m\.urdf: joint 'j': unsupported joint type 'floating'"),
    (lambda t: (_mesh_urdf(t), {"contacts": [{"link": "ghost", "xyz": [0, 0, 0], "normal": [0, 0, 1]}]}),
     r"m\.urdf \+ <anchors>: contacts\[0\]\.link: unknown link 'ghost'"),
    (lambda t: (_mesh_urdf(t), {"root": "nope"}), r"root: link 'nope' not in"),
    (lambda t: (_mesh_urdf(t), {"colour": 1}), r"unknown key\(s\) colour"),
])
def test_urdf_errors(tmp_path, make, pattern):
    path, anchors = make(tmp_path)
    with pytest.raises(HandSpecError, match=pattern):
        import_hand(path, anchors)


def test_mjcf_errors(tmp_path):
    ball = tmp_path / "ball.xml"
    ball.write_text("""<mujoco><worldbody><body name="base"><geom size="0.01"/>
      <body name="f"><joint name="jb" type="ball"/><geom size="0.01"/></body></body></worldbody></mujoco>""")
    with pytest.raises(HandSpecError, match=r"ball\.xml: joint 'jb': unsupported joint type mjJNT_BALL"):
        import_hand(ball)
    missing = tmp_path / "missing.xml"
    missing.write_text("""<mujoco><asset><mesh name="m" file="gone.stl"/></asset><worldbody><body name="base">
      <geom type="mesh" mesh="m"/></body></worldbody></mujoco>""")
    with pytest.raises(HandSpecError, match=r"missing\.xml: MuJoCo cannot load it: .*gone\.stl"):
        import_hand(missing)
    with pytest.raises(HandSpecError, match=r"anchors\.yaml: anchor YAML not found"):
        import_hand(ball, tmp_path / "anchors.yaml")
    with pytest.raises(HandSpecError, match=r"unknown hand format '\.obj'"):
        (tmp_path / "x.obj").write_text("")
        import_hand(tmp_path / "x.obj")


ALLEGRO_XML = SHARED_VENDOR / "allegro_menagerie" / "right_hand.xml"


@pytest.mark.skipif(not ALLEGRO_XML.is_file(), reason="../shared/hands_vendor/allegro_menagerie not present")
def test_menagerie_allegro_imports_to_builtin_kinematics(allegro_spec):
    spec = import_hand(ALLEGRO_XML, config_path("hands", "allegro_menagerie_anchors.yaml"))
    assert spec.dof_names == allegro_spec.dof_names and set(spec.link_names) == set(allegro_spec.link_names)
    (pa, ra), (pb, rb) = _same_fk(allegro_spec, spec, lambda n: n, seed=64)
    np.testing.assert_allclose(pb, pa, atol=1e-6)
    np.testing.assert_allclose(rb, ra, atol=1e-5)
    for name in allegro_spec.link_names:
        ours, theirs = allegro_spec.link(name).collision, spec.link(name).collision
        assert [(p.type, p.size) for p in ours] == [(p.type, pytest.approx(p.size)) for p in theirs], name
