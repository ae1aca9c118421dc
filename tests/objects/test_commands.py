"""CLI tests through adfg_warp.cli.main: generate, ingest (rejections, warnings, nothing ingested), preview."""

from __future__ import annotations

import json

import pytest
import trimesh

from adfg_warp.cli import main
from adfg_warp.objects.asset import procedural_name
from adfg_warp.objects.generators import generate
from adfg_warp.objects.store import load_asset_dir


def _last_json(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_generate_ingest_preview(tmp_path, capsys):
    out = tmp_path / "gen"
    assert main(["assets", "generate", "--category", "stapler", "--count", "2", "--seed", "5", "--out", str(out),
                 "--json", "--no-progress"]) == 0
    summary = _last_json(capsys)
    assert summary["count"] == 2 and summary["categories"]["stapler"]["count"] == 2
    assert [a.name for a in load_asset_dir(out)] == ["stapler_0000005", "stapler_0000006"]
    assert [a.name for a in load_asset_dir(out)] == [procedural_name("stapler", s) for s in (5, 6)]

    asset = generate("stapler", 1)
    good = tmp_path / "in" / "stapler_mm.obj"
    good.parent.mkdir()
    trimesh.Trimesh(asset.vertices * 1000, asset.faces, process=False).export(str(good))
    (tmp_path / "in" / "broken.stl").write_bytes(b"")
    ingested = tmp_path / "ingested"
    assert main(["assets", "ingest", str(tmp_path / "in"), "--category", "stapler", "--out", str(ingested),
                 "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # stdout holds the JSON line only; rejections go to stderr
    assert summary["accepted"] == 1 and summary["rejected"] == 1 and summary["units"] == ["mm"]
    assert summary["rejections"][0]["path"].endswith("broken.stl")
    assert "0 bytes" in summary["rejections"][0]["reason"]
    assert "rejected" in captured.err and "broken.stl" in captured.err

    sheet = tmp_path / "sheet.png"
    assert main(["assets", "preview", str(out), "--out", str(sheet), "--json"]) == 0
    assert _last_json(capsys)["drawn"] == 2
    assert sheet.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_nothing_ingested_exits_2_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / "zero.stl").write_bytes(b"")
    (tmp_path / "in" / "junk.ply").write_bytes(b"garbage" * 20)
    out = tmp_path / "out"
    assert main(["assets", "ingest", str(tmp_path / "in"), "--category", "drill", "--out", str(out), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert [line.split(": ")[1] for line in lines[:2]] == [f"rejected {tmp_path / 'in' / 'junk.ply'}",
                                                           f"rejected {tmp_path / 'in' / 'zero.stl'}"]
    assert "nothing ingested: all 2 file(s) rejected" in lines[-1] and len(lines) == 3
    assert not out.exists()
    (tmp_path / "empty").mkdir()
    assert main(["assets", "ingest", str(tmp_path / "empty"), "--category", "drill", "--out", str(out)]) == 2
    assert "empty: no mesh files" in capsys.readouterr().err and not out.exists()


def test_keep_largest_warns_with_the_dropped_area(tmp_path, capsys):
    body = trimesh.creation.box((0.2, 0.05, 0.05))
    button = trimesh.creation.box((0.02, 0.02, 0.02))
    button.apply_translation((0.15, 0, 0))
    path = tmp_path / "two.stl"
    trimesh.util.concatenate([body, button]).export(str(path))
    area = 100.0 * button.area / (body.area + button.area)
    out = tmp_path / "out"
    assert main(["assets", "ingest", str(path), "--category", "drill", "--out", str(out), "--keep", "largest",
                 "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["dropped_components"]["drill_two"]["count"] == 1
    assert captured.err.strip() == (f"adfg-warp assets ingest: warning: two.stl: keep=largest dropped 1 of 2 connected "
                                    f"components, {area:.1f} % of the surface area (keep=all, the default, keeps them)")
    assert main(["assets", "ingest", str(path), "--category", "drill", "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and json.loads(captured.out)["dropped_components"] == {}
    assert len(load_asset_dir(out)[0].faces) == 24


def test_bad_arguments_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:  # argparse's exit while parsing: before any work
        main(["assets", "generate", "--category", "drill", "--count", "0", "--out", str(tmp_path / "g")])
    assert exc.value.code == 2 and not (tmp_path / "g").exists()
    assert capsys.readouterr().err == ("adfg-warp assets generate: error: argument --count: 0: must be an integer "
                                       ">= 1\n")
    with pytest.raises(SystemExit) as exc:
        main(["assets", "preview", str(tmp_path), "--out", str(tmp_path / "s.png"), "--max-count", "-1"])
    assert exc.value.code == 2 and "argument --max-count: -1: must be an integer >= 1" in capsys.readouterr().err
    assert main(["assets", "preview", str(tmp_path / "nothing"), "--out", str(tmp_path / "s.png")]) == 2
    assert "asset directory not found" in capsys.readouterr().err
