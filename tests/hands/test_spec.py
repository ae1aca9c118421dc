"""HandSpec loading, YAML round trip and validation errors (each naming the file and the element)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from adfg_warp.config import config_path
from adfg_warp.errors import HandSpecError
from adfg_warp.hands.spec import (
    list_builtin_hands,
    load_hand_spec,
    save_hand_spec,
    spec_from_dict,
    spec_to_dict,
)
from adfg_warp.rotations import matrix_to_rpy, quat_from_rpy, quat_to_matrix


def test_builtin_hands(shadow_spec, allegro_spec):
    assert {"shadow", "allegro"} <= set(list_builtin_hands())
    assert shadow_spec.dof_count == 22 and len(shadow_spec.links) == 23 and shadow_spec.root == "palm"
    assert allegro_spec.dof_count == 16 and len(allegro_spec.links) == 21
    for spec in (shadow_spec, allegro_spec):
        assert [f.name for f in spec.functional] == ["index", "middle", "thumb"]
        assert len([g for f in spec.functional if f.name == "thumb" for g in f.gf]) == 3
        # topological order: every parent precedes its child
        order = {n: i for i, n in enumerate(spec.link_names)}
        assert all(order[j.parent] < order[j.child] for j in spec.joints)
        assert spec.contacts and spec.anchor_grasp and spec.flexion


def test_yaml_round_trip(tmp_path, shadow_spec):
    path = save_hand_spec(shadow_spec, tmp_path / "copy.yaml")
    again = load_hand_spec(path)
    assert again.dof_names == shadow_spec.dof_names
    for a, b in zip(again.joints, shadow_spec.joints):
        assert a.name == b.name and a.parent == b.parent and np.allclose(a.xyz, b.xyz) and np.allclose(a.quat, b.quat)
        assert (a.lower, a.upper, *a.axis) == pytest.approx((b.lower, b.upper, *b.axis))
    assert again.contacts == shadow_spec.contacts
    assert again.functional == shadow_spec.functional


def test_rpy_conversion_round_trip():
    for rpy in [(0.3, -0.2, 0.5), (0, 0.785, 0), (-1.0, 0.4, 2.5)]:
        m = quat_to_matrix(quat_from_rpy(rpy))
        cr, sr, cp, sp = np.cos(rpy[0]), np.sin(rpy[0]), np.cos(rpy[1]), np.sin(rpy[1])
        cy, sy = np.cos(rpy[2]), np.sin(rpy[2])
        rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        np.testing.assert_allclose(m, rz @ ry @ rx, atol=1e-12)
        np.testing.assert_allclose(matrix_to_rpy(m), rpy, atol=1e-12)
    for rpy in [(0.4, -np.pi / 2 + 6e-6, 1.1), (-0.7, np.pi / 2 - 3e-7, 0.2)]:  # next to gimbal lock: still exact
        m = quat_to_matrix(quat_from_rpy(rpy))
        np.testing.assert_allclose(quat_to_matrix(quat_from_rpy(matrix_to_rpy(m))), m, atol=1e-12)


def _base():
    return yaml.safe_load(config_path("hands", "allegro.yaml").read_text())


def _mutate(fn):
    data = copy.deepcopy(_base())
    fn(data)
    return data


def _joint(data, name):
    return next(j for j in data["joints"] if j["name"] == name)


@pytest.mark.parametrize("mutate, pattern", [
    (lambda d: _joint(d, "ffj1").update(parent="nolink"), r"joint 'ffj1'\.parent: unknown link 'nolink'"),
    (lambda d: _joint(d, "ffj1").update(limits=[1.0, -1.0]), r"joint 'ffj1'\.limits: lower 1.0 > upper -1.0"),
    (lambda d: _joint(d, "ffj1").update(type="ball"), r"joint 'ffj1'\.type: unknown joint type 'ball'"),
    (lambda d: _joint(d, "ffj1").update(axis=[0, 0, 0]), r"joint 'ffj1'\.axis: direction has zero length"),
    (lambda d: _joint(d, "ffj1").update(mimic={"joint": "nojoint"}), r"mimic\.joint: 'nojoint' is not a movable joint"),
    (lambda d: d["links"]["palm"]["collision"][0].update(size=[0.1, -0.1, 0.1]),
     r"links\.palm\.collision\[0\]\.size: box sizes must be > 0"),
    (lambda d: d["links"]["palm"]["collision"][0].update(size=[0.1]),
     r"links\.palm\.collision\[0\]\.size: a box needs 3"),
    (lambda d: d["links"]["palm"]["collision"][0].update(type="cone"), r"unknown primitive type 'cone'"),
    (lambda d: d["links"]["palm"]["collision"][0].update(points=-3),
     r"collision\[0\]\.points: expected a point count >= 0"),
    (lambda d: d["joints"].append({"name": "extra", "type": "fixed", "parent": "mf_tip", "child": "ff_tip"}),
     r"link 'ff_tip' already has parent joint 'ff_tip_joint'"),
    (lambda d: (d["links"].update(a={}, b={}), d["joints"].extend([
        {"name": "ab", "type": "fixed", "parent": "a", "child": "b"},
        {"name": "ba", "type": "fixed", "parent": "b", "child": "a"}])), r"not connected to the root 'palm'"),
    (lambda d: d.update(root="nowhere"), r"root: root link 'nowhere' is not in links"),
    (lambda d: d["functional"]["index"]["anchors"][0].update(link="ghost"),
     r"functional\.index\.anchors\[0\]\.link: unknown link 'ghost'"),
    (lambda d: d["contacts"][0].pop("normal"), r"contacts\[0\]: missing 'normal'"),
    (lambda d: d["flexion"].update(ff_tip_joint=1), r"flexion\.ff_tip_joint: not an independent movable joint"),
    (lambda d: d["flexion"].update(ffj1=2), r"flexion\.ffj1: sign must be \+1 or -1"),
    (lambda d: d.update(colour="red"), r"top level: unknown key\(s\) 'colour'"),
    (lambda d: d["collision_ignore"].append(["palm", "elbow"]), r"collision_ignore: unknown link 'elbow'"),
])
def test_validation_errors_name_file_and_element(mutate, pattern):
    with pytest.raises(HandSpecError, match=r"bad\.yaml: .*" + pattern):
        spec_from_dict(_mutate(mutate), source="bad.yaml")


def test_unknown_builtin_and_missing_file(tmp_path):
    with pytest.raises(HandSpecError, match="no built-in hand of that name; built-in: allegro"):
        load_hand_spec("octopus")
    with pytest.raises(HandSpecError, match="hand spec file not found"):
        load_hand_spec(tmp_path / "none.yaml")
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: [unclosed")
    with pytest.raises(HandSpecError, match="broken.yaml: not valid YAML"):
        load_hand_spec(bad)


def test_spec_to_dict_is_loadable(allegro_spec):
    again = spec_from_dict(spec_to_dict(allegro_spec), source="again")
    assert again.link_names == allegro_spec.link_names and again.flexion == allegro_spec.flexion


def test_spec_from_attrs_reads_the_datasets_json_exactly():
    """A dataset's hand_spec attribute is JSON: a small number such as 2e-06 stays a number (YAML 1.1 reads it as a
    string, and validate then failed on a LEAP dataset); a YAML attribute still reads."""
    import json

    from adfg_warp.hands.spec import load_hand_spec, spec_from_attrs, spec_from_dict, spec_to_dict

    data = spec_to_dict(load_hand_spec("allegro"))
    link = next(iter(data["links"].values()))
    link["collision"][0]["xyz"] = [2e-06, 0.0, 0.0]
    spec = spec_from_attrs({"hand_spec": json.dumps(data)}, "d.h5")
    first = spec.links[0] if isinstance(spec.links, (list, tuple)) else next(iter(spec.links.values()))
    assert first.collision[0].xyz[0] == 2e-06
    with pytest.raises(HandSpecError):  # what YAML 1.1 makes of the same text: '2e-06' is a string
        spec_from_dict(yaml.safe_load(json.dumps(data)), source="d.h5")
    text = yaml.safe_dump(spec_to_dict(load_hand_spec("allegro")))
    assert spec_from_attrs({"hand_spec": text}, "d.h5").name == "allegro"
