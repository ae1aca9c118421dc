"""``dataset export --format html``: the page parses, embeds the selection, decimates, renders in headless Chromium."""

from __future__ import annotations

import json
import shutil
import subprocess
from html.parser import HTMLParser

import numpy as np
import pytest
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


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed (apt-get install chromium)")
def test_headless_chromium_renders(dataset, tmp_path):
    import matplotlib.image as mpimg

    export_html(dataset, tmp_path, select="0")
    shot = tmp_path / "shot.png"
    subprocess.run(["chromium", "--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                    "--enable-unsafe-swiftshader", "--window-size=1000,650", "--virtual-time-budget=5000",
                    f"--screenshot={shot}", (tmp_path / "grasps.html").as_uri()],
                   check=True, capture_output=True, timeout=120)
    image = mpimg.imread(shot)[..., :3]
    canvas = image[:600, :690]  # the WebGL canvas (the side list is on the right)
    drawn = np.any(canvas < 0.97, axis=-1).mean()
    blue = ((canvas[..., 2] > canvas[..., 0] + 0.15) & (canvas[..., 2] > 0.5)).mean()  # the grasp part
    assert drawn > 0.02, f"the canvas is blank ({drawn:.1%} non-white pixels)"
    assert blue > 0.001, "no grasp-part (blue) pixels: the object mesh was not drawn with its part colours"
    r, g, b = canvas[..., 0], canvas[..., 1], canvas[..., 2]
    skin = ((r > 0.7) & (g > 0.5) & (g < r - 0.04) & (b < g - 0.04)).mean()  # the translucent hand over white
    assert skin > 0.005, f"the hand was not drawn ({skin:.2%} hand-coloured pixels)"


def test_synth_preview_writes_the_page_beside_the_png(tmp_path, capsys):
    png = tmp_path / "p.png"
    assert cli_main(["synth", "--out", str(tmp_path / "g.h5"), "--category", "spray_bottle", "--scale-subset", "14",
                     "--grasps", "2", "--steps", "2", "--keep-rejected", "--no-progress", "--json",
                     "--preview", str(png)]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["preview_html"] == str(tmp_path / "p.html") and png.exists()
    body = [a for t, a in _parse(tmp_path / "p.html").tags if t == "body"][0]
    assert body["data-grasp-count"] == str(summary["accepted"] or 2)  # accepted ones, else every stored row
