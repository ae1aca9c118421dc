"""HandModel arrays: names, shapes and dtypes per docs/conventions.md; surface sampling; self-collision pairs."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from adfg_warp.errors import HandSpecError
from adfg_warp.hands.model import HandModel, JointType, PrimType
from adfg_warp.hands.sampling import primitive_sdf, sample_primitive
from adfg_warp.rotations import quat_to_matrix


def test_arrays_follow_conventions(shadow_spec):
    m = HandModel.from_spec(shadow_spec, "cpu")
    L, D = m.link_count, m.dof_count
    assert (L, m.joint_count, D) == (23, 22, 22)
    expect = {"link_parent": (wp.int32, L), "link_X_parent": (wp.transform, L), "link_joint_axis": (wp.vec3, L),
              "link_joint_type": (wp.int32, L), "link_dof": (wp.int32, L), "link_mimic_scale": (wp.float32, L),
              "link_mimic_offset": (wp.float32, L), "joint_lower": (wp.float32, D), "joint_upper": (wp.float32, D),
              "prim_link": (wp.int32, 18), "prim_type": (wp.int32, 18), "prim_X_link": (wp.transform, 18),
              "prim_size": (wp.vec3, 18), "anchor_func_offsets": (wp.int32, 4)}
    for name, (dtype, n) in expect.items():
        arr = getattr(m, name)
        assert arr.dtype == dtype and arr.shape[0] == n, name
    assert m.prim_pair.dtype == wp.vec2i
    for name in ("surface", "contact", "anchor_grasp", "anchor_func"):
        link, local, normal = m.point_set(name)
        assert link.dtype == wp.int32 and local.dtype == wp.vec3 and link.shape == local.shape
        assert (normal is not None) == (name in ("surface", "contact"))
    parent = m.host["link_parent"]
    assert parent[0] == -1 and all(parent[i] < i for i in range(1, L))
    assert m.host["link_joint_type"][0] == JointType.FIXED and m.host["link_dof"][0] == -1
    assert sorted(m.host["link_dof"][1:]) == list(range(D))
    offsets = m.host["anchor_func_offsets"]
    assert offsets[0] == 0 and offsets[-1] == m.point_count("anchor_func")
    assert m.functional_fingers == ["index", "middle", "thumb"]
    assert m.gf_names == ["index", "middle", "thumb_palm", "thumb_index", "thumb_middle"]
    assert list(m.host["gf_finger"]) == [0, 1, 2, 2, 2]
    assert m.point_count("fa") == 3
    flex = m.host["dof_flex_sign"]
    assert flex[m.dof_index("FFJ3")] == 1 and flex[m.dof_index("THJ1")] == -1 and flex[m.dof_index("FFJ4")] == 0
    assert 300 <= m.point_count("surface") <= 1200
    # FK chain tables: as wide as the deepest chain (little finger and thumb: 5 joints), padded with fixed steps
    assert m.host["fk_chain_dof"].shape == (L, 5)
    lf = m.link_names.index("lfdistal")
    assert [m.dof_names[d] for d in m.host["fk_chain_dof"][lf]] == ["LFJ5", "LFJ4", "LFJ3", "LFJ2", "LFJ1"]
    assert list(m.host["fk_chain_dof"][m.link_names.index("ffknuckle")]) == [m.dof_index("FFJ4"), -1, -1, -1, -1]
    np.testing.assert_allclose(np.linalg.norm(m.host["contact_normal"], axis=1), 1, atol=1e-6)


def test_surface_points_lie_on_their_primitives(shadow_spec):
    m = HandModel.from_spec(shadow_spec, "cpu", point_count=600, seed=3)
    h = m.host
    for i, (link, local, _normal) in enumerate(zip(h["surface_link"], h["surface_local"], h["surface_normal"])):
        dists = []
        for c in np.nonzero(h["prim_link"] == link)[0]:
            rot, pos = quat_to_matrix(h["prim_X_link"][c, 3:]), h["prim_X_link"][c, :3]
            kind = ["sphere", "capsule", "box"][h["prim_type"][c]]
            dists.append(primitive_sdf(kind, h["prim_size"][c], ((local - pos) @ rot)[None])[0])
        assert min(abs(d) for d in dists) < 1e-5, i  # on one primitive
        assert min(dists) > -2e-4, i  # not buried in another primitive of the same link
    np.testing.assert_allclose(np.linalg.norm(h["surface_normal"], axis=1), 1, atol=1e-5)


@pytest.mark.parametrize("kind, size", [("sphere", (0.02, 0, 0)), ("capsule", (0.01, 0.03, 0)),
                                        ("box", (0.01, 0.02, 0.03))])
def test_primitive_sampling_is_on_surface_and_uniform(kind, size):
    pts, nrm = sample_primitive(kind, size, 4000, np.random.default_rng(0))
    np.testing.assert_allclose(primitive_sdf(kind, size, pts), 0, atol=1e-9)
    # outward normals: a small step along the normal leaves the primitive
    assert (primitive_sdf(kind, size, pts + 1e-4 * nrm) > 0).all()
    # area uniformity: the fraction of points with z > 0 is one half by symmetry
    assert abs((pts[:, 2] > 0).mean() - 0.5) < 0.03


def test_sampling_is_seeded_and_configurable(shadow_spec):
    a = HandModel.from_spec(shadow_spec, "cpu", seed=7).host["surface_local"]
    b = HandModel.from_spec(shadow_spec, "cpu", seed=7).host["surface_local"]
    c = HandModel.from_spec(shadow_spec, "cpu", seed=8).host["surface_local"]
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.allclose(a, c)
    sparse = HandModel.from_spec(shadow_spec, "cpu", point_density=4000).point_count("surface")
    dense = HandModel.from_spec(shadow_spec, "cpu", point_density=20000).point_count("surface")
    assert sparse < a.shape[0] < dense
    counted = HandModel.from_spec(shadow_spec, "cpu", point_count=500).point_count("surface")
    assert 400 <= counted <= 500  # a few points inside neighbouring primitives of the same link are dropped
    with pytest.raises(HandSpecError, match="must be > 0"):
        HandModel.from_spec(shadow_spec, "cpu", point_density=-1)


def test_prim_pairs_skip_same_adjacent_and_ignored_links(shadow_spec):
    m = HandModel.from_spec(shadow_spec, "cpu", point_count=64)
    names = m.link_names
    link = m.host["prim_link"]
    pairs = {(names[link[i]], names[link[j]]) for i, j in m.host["prim_pair"]}
    assert all(i < j for i, j in m.host["prim_pair"])
    assert all(a != b for a, b in pairs)
    assert ("palm", "ffproximal") not in pairs  # collision-adjacent through the primitive-less knuckle
    assert ("thproximal", "thmiddle") not in pairs  # through thhub
    assert ("ffproximal", "ffmiddle") not in pairs  # parent and child
    assert ("palm", "lfproximal") not in pairs  # listed in collision_ignore
    assert ("ffdistal", "thdistal") in pairs and ("ffproximal", "mfproximal") in pairs
    assert ("palm", "ffdistal") in pairs
    assert m.host["prim_type"][0] == PrimType.BOX


@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_flexion_moves_pads_along_their_outward_normals(hand, shadow_spec, allegro_spec):
    """Data check of the built-in specs: closing the inward-flexion joints pushes every fingertip contact candidate
    along its outward normal (into a grasped object), so pad sides, normals and flexion signs agree."""
    from hands_helpers import reference_fk

    from adfg_warp.hands import layout

    spec = {"shadow": shadow_spec, "allegro": allegro_spec}[hand]
    h = HandModel.from_spec(spec, "cpu", point_count=64).host
    lo, hi = h["joint_lower"], h["joint_upper"]
    q0 = layout.make_q(np.zeros((1, 3)), np.eye(3)[None], (lo + 0.2 * (hi - lo))[None])
    q1 = q0.copy()
    q1[:, layout.JOINT_START:] += 0.2 * h["dof_flex_sign"]
    (p0, r0), (p1, r1) = reference_fk(spec, q0), reference_fk(spec, q1)
    link, local = h["contact_link"], h["contact_local"]
    w0 = p0[0, link] + np.einsum("pij,pj->pi", r0[0, link], local)
    w1 = p1[0, link] + np.einsum("pij,pj->pi", r1[0, link], local)
    along = ((w1 - w0) * np.einsum("pij,pj->pi", r0[0, link], h["contact_normal"])).sum(1)
    tips = np.array([spec.link_names[i].endswith(("distal", "tip")) for i in link])
    assert (along[tips] > 2e-3).all(), along[tips]
    assert (along > -1e-9).all()


def test_per_primitive_point_counts(allegro_spec):
    import dataclasses

    palm = allegro_spec.links[0]
    box = dataclasses.replace(palm.collision[0], point_count=37)
    links = (dataclasses.replace(palm, collision=(box,)),) + allegro_spec.links[1:]
    spec = dataclasses.replace(allegro_spec, links=links)
    h = HandModel.from_spec(spec, "cpu", point_count=300).host
    assert (h["surface_link"] == 0).sum() == 37
    assert len(h["surface_link"]) == 300


def test_declared_fields_are_the_host_form(allegro_spec):
    """Every declared array field of HandModel is one host array, with its values, and nothing else is."""
    m = HandModel.from_spec(allegro_spec, "cpu", point_count=200)
    assert set(HandModel.array_names()) == set(m.host)
    for name in HandModel.array_names():
        device, host = getattr(m, name), m.host[name]
        np.testing.assert_array_equal(device.numpy().reshape(host.shape), host, err_msg=name)
    assert m.link_joint_names[0] == "" and m.link_joint_names[1:] == tuple(
        allegro_spec.parent_joint(n).name for n in allegro_spec.link_names[1:])
    with pytest.raises(HandSpecError, match="build_host_arrays"):
        HandModel.from_host(allegro_spec, {k: v for k, v in m.host.items() if k != "prim_size"})


def test_enum_codes_match_the_kernels_and_the_spec():
    from adfg_warp.kernels import primitives, rotation

    from adfg_warp.hands.spec import JOINT_TYPES, PRIM_TYPES

    assert PRIM_TYPES == ("sphere", "capsule", "box") and JOINT_TYPES == ("fixed", "revolute", "prismatic")
    assert [int(t) for t in PrimType] == [0, 1, 2] and [int(t) for t in JointType] == [0, 1, 2]
    assert (primitives.PRIM_SPHERE, primitives.PRIM_CAPSULE, primitives.PRIM_BOX) == tuple(PrimType)
    assert (rotation.JOINT_REVOLUTE, rotation.JOINT_PRISMATIC) == (JointType.REVOLUTE, JointType.PRISMATIC)
