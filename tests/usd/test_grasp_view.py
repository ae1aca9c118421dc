"""``dataset export --format html``: the page parses, embeds the selection, decimates, renders in headless Chromium."""

from __future__ import annotations

import json
from html.parser import HTMLParser

import numpy as np
import pytest
import screenshot_html  # tools/ is on pytest's pythonpath
from grasp_data import make_dataset

from adfg_warp.cli import main as cli_main
from adfg_warp.usd.grasp_view import decimate, export_html, preview_html


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.external, self.data, self._in_data = [], [], "", False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append((tag, attrs))
        for key in ("src", "href"):
            if attrs.get(key):
                self.external.append(attrs[key])
        self._in_data = tag == "script" and attrs.get("id") == "data"

    def handle_endtag(self, tag):
        self._in_data = False

    def handle_data(self, data):
        if self._in_data:
            self.data += data


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("ds") / "d.h5")


def _parse(path):
    page = _Page()
    page.feed(path.read_text())
    page.close()
    return page


def test_page_parses_and_embeds_selection(dataset, tmp_path):
    summary = export_html(dataset, tmp_path, select="1:4")
    page = _parse(tmp_path / "grasps.html")
    assert page.external == []  # nothing loaded from anywhere: the page works offline
    body = [a for t, a in page.tags if t == "body"][0]
    assert body["data-grasp-count"] == "3" and summary["grasps"] == 3
    data = json.loads(page.data)
    assert [g["row"] for g in data["grasps"]] == [1, 2, 3]
    assert data["grasps"][2]["validated"] and not data["grasps"][2]["success"]
    for obj in data["objects"].values():
        assert len(obj["colours"]) == len(obj["faces"]) and max(obj["faces"]) < len(obj["vertices"]) // 3
    assert len(data["hand_mesh"]["link"]) * 9 == len(data["hand_mesh"]["pos"])
    assert summary["bytes"] < 2_000_000


def test_cli_html_and_preview_companion(dataset, tmp_path):
    assert cli_main(["dataset", "export", str(dataset), str(tmp_path / "v.html"), "--format", "html",
                     "--include-rejected"]) == 0
    assert _parse(tmp_path / "v.html").tags[0][0] == "html"
    assert json.loads(_parse(tmp_path / "v.html").data)["grasps"][-1]["row"] == 5
    out = preview_html(dataset, tmp_path / "grasps.png")
    assert out.endswith("grasps.html")
    assert [g["row"] for g in json.loads(_parse(tmp_path / "grasps.html").data)["grasps"]] == [0, 2, 4]  # accepted


def test_decimate_keeps_labels_and_bounds():
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 80), np.linspace(0.05, np.pi - 0.05, 60))
    verts = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1).reshape(-1, 3)
    idx = np.arange(80 * 60).reshape(60, 80)
    faces = np.concatenate([np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:]], -1).reshape(-1, 3),
                            np.stack([idx[:-1, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 3)])
    labels = (verts[faces[:, 0], 2] > 0).astype(np.int8)
    v2, f2, l2 = decimate(verts, faces, labels, 1500)
    assert len(f2) <= 1500 < len(faces) and len(l2) == len(f2) and f2.max() < len(v2)
    assert set(l2.tolist()) == {0, 1}
    assert np.all(np.abs(v2).max(0) <= np.abs(verts).max(0) + 1e-12)
    same = decimate(verts, faces, labels, len(faces))
    assert same[1] is faces


@pytest.mark.skipif(screenshot_html.chromium() is None,
                    reason="chromium is not installed (apt-get install chromium)")
def test_headless_chromium_renders(dataset, tmp_path, capsys):
    """tools/screenshot_html.py: the viewer's canvas is drawn (grey-level variance, the grasp part's blue, the
    translucent hand); a page that draws nothing counts as blank (exit 1)."""
    export_html(dataset, tmp_path, select="0")
    assert screenshot_html.main([str(tmp_path / "grasps.html"), str(tmp_path / "shot.png")]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats["size"] == [1000, 650] and not stats["blank"]
    assert stats["canvas_variance"] > 1e-3, stats
    assert stats["non_white"] > 0.02, f"the canvas is blank ({stats['non_white']:.1%} non-white pixels)"
    assert stats["grasp_blue"] > 0.001, "no grasp-part (blue) pixels: the object was not drawn with its part colours"
    assert stats["hand_skin"] > 0.005, f"the hand was not drawn ({stats['hand_skin']:.2%} hand-coloured pixels)"
    empty = tmp_path / "empty.html"
    empty.write_text("<!DOCTYPE html><html><body style='background:#fff'></body></html>")
    assert screenshot_html.main([str(empty), str(tmp_path / "empty.png")]) == 1
    assert json.loads(capsys.readouterr().out)["blank"]


def test_synth_preview_writes_the_page_beside_the_png(tmp_path, capsys):
    png = tmp_path / "p.png"
    assert cli_main(["synth", "--out", str(tmp_path / "g.h5"), "--category", "spray_bottle", "--scale-subset", "14",
                     "--grasps", "2", "--steps", "2", "--keep-rejected", "--no-progress", "--json",
                     "--preview", str(png)]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["preview_html"] == str(tmp_path / "p.html") and png.exists()
    body = [a for t, a in _parse(tmp_path / "p.html").tags if t == "body"][0]
    assert body["data-grasp-count"] == str(summary["accepted"] or 2)  # accepted ones, else every stored row
