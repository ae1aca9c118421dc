"""CLI smoke tests through adfg_warp.cli.main: generate, ingest (with rejections), preview."""

from __future__ import annotations

import json

import trimesh

from adfg_warp.cli import main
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
    assert [a.name for a in load_asset_dir(out)] == ["stapler_000005", "stapler_000006"]

    asset = generate("stapler", 1)
    good = tmp_path / "in" / "stapler_mm.obj"
    good.parent.mkdir()
    trimesh.Trimesh(asset.vertices * 1000, asset.faces, process=False).export(str(good))
    (tmp_path / "in" / "broken.stl").write_bytes(b"")
    ingested = tmp_path / "ingested"
    assert main(["assets", "ingest", str(tmp_path / "in"), "--category", "stapler", "--out", str(ingested),
                 "--file-size-mb", "none", "--json"]) == 0
    summary = _last_json(capsys)
    assert summary["accepted"] == 1 and summary["rejected"] == 1 and summary["units"] == ["mm"]
    assert summary["rejections"][0]["path"].endswith("broken.stl")
    assert "0 bytes" in summary["rejections"][0]["reason"]

    sheet = tmp_path / "sheet.png"
    assert main(["assets", "preview", str(out), "--out", str(sheet), "--json"]) == 0
    assert _last_json(capsys)["drawn"] == 2
    assert sheet.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_arguments_exit_2(tmp_path, capsys):
    assert main(["assets", "generate", "--category", "drill", "--count", "0", "--out", str(tmp_path)]) == 2
    assert "--count 0" in capsys.readouterr().err
    assert main(["assets", "preview", str(tmp_path / "nothing"), "--out", str(tmp_path / "s.png")]) == 2
    assert "asset directory not found" in capsys.readouterr().err
