"""``adfg-warp hands`` sub-commands through ``adfg_warp.cli.main``."""

from __future__ import annotations

import json

import mujoco
import pytest
from hands_helpers import gym_hand_dir

from adfg_warp.cli import main
from adfg_warp.config import config_path
from adfg_warp.hands.spec import load_hand_spec


def _summary(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_list(capsys):
    assert main(["hands", "list", "--json"]) == 0
    assert {"shadow", "allegro"} <= set(_summary(capsys)["hands"])


def test_show_builtin_and_path(capsys):
    assert main(["hands", "show", "shadow", "--device", "cpu", "--json"]) == 0
    out = capsys.readouterr().out
    assert "FFJ3" in out and "revolute" in out and "+90.0] deg" in out
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["dof"] == 22 and summary["functional"] == ["index", "middle", "thumb"]
    assert summary["contact"] == len(load_hand_spec("shadow").contacts)
    assert main(["hands", "show", str(config_path("hands", "allegro.yaml")), "--device", "cpu", "--json"]) == 0
    assert _summary(capsys)["dof"] == 16


def test_export_both_formats(tmp_path, capsys):
    out = tmp_path / "allegro.xml"
    assert main(["hands", "export", "allegro", "--format", "mjcf", "--out", str(out), "--free-root", "--json"]) == 0
    assert _summary(capsys)["out"] == str(out)
    assert mujoco.MjModel.from_xml_path(str(out)).njnt == 17
    urdf = tmp_path / "shadow.urdf"
    assert main(["hands", "export", "shadow", "--format", "urdf", "--out", str(urdf)]) == 0
    assert urdf.read_text().count("<joint ") == 22


def test_import_writes_loadable_spec(tmp_path, capsys):
    out = tmp_path / "gym.yaml"
    args = ["hands", "import", str(gym_hand_dir() / "reach.xml"), "--anchors",
            str(config_path("hands", "shadow_gym_anchors.yaml")), "--out", str(out), "--json"]
    assert main(args) == 0
    assert _summary(capsys)["dof"] == 22
    assert load_hand_spec(out).dof_count == 22


def test_bad_input_is_one_line_and_exit_2(capsys):
    assert main(["hands", "show", "octopus"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no built-in hand" in err
    with pytest.raises(SystemExit) as exc:
        main(["hands", "export", "shadow", "--format", "obj", "--out", "x"])
    assert exc.value.code == 2
