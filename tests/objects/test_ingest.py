"""Ingestion: units, holes, NaNs, empty and non-mesh files, filters, components (kept whole by default, overlap
reported), held-out-style assemblies, the raw → canonical transform, canonical frame, batches."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from adfg_warp.errors import AssetError
from adfg_warp.objects.frame import apply_transform, canonical_transform, mesh_report
from adfg_warp.objects.generators import generate
from adfg_warp.objects.ingest import IngestFilters, IngestWarning, ingest_mesh, ingest_paths

NO_SIZE = IngestFilters(file_size_mb=None, face_count=(10, 1_000_000))


def _drill_mesh(scale: float = 1.0) -> trimesh.Trimesh:
    asset = generate("drill", 1)
    return trimesh.Trimesh(asset.vertices * scale, asset.faces, process=False)


def _export(mesh: trimesh.Trimesh, path) -> str:
    mesh.export(str(path))
    return str(path)


def test_millimetre_mesh_is_detected_and_converted(tmp_path):
    mesh = _drill_mesh(1000.0)  # ~193 file units
    asset = ingest_mesh(_export(mesh, tmp_path / "drill_mm.stl"), "drill", filters=NO_SIZE)
    assert asset.meta["unit"] == "mm" and asset.meta["unit_detected"]
    assert asset.meta["unit_factor"] == pytest.approx(1e-3)
    np.testing.assert_allclose(asset.extent, generate("drill", 1).extent, rtol=1e-5)
    assert asset.face_labels is None and asset.source.endswith("drill_mm.stl")
    assert asset.meta["mesh"]["watertight"]
    # STL stores one vertex per face corner: merging rebuilds the shared vertices.
    assert asset.meta["merged_vertex_count"] > 0


def test_ambiguous_unit_is_refused_with_the_fix(tmp_path):
    path = _export(_drill_mesh(25.0), tmp_path / "huge.obj")  # ~4.8 units: 4.8 m, 4.8 cm, 4.8 mm: none plausible
    with pytest.raises(AssetError, match=r"huge\.obj: cannot infer the unit.*unit='normalized'"):
        ingest_mesh(path, "drill", filters=NO_SIZE)
    asset = ingest_mesh(path, "drill", unit="normalized", filters=NO_SIZE)
    assert asset.extent == pytest.approx(np.sqrt(0.15 * 0.30))
    assert ingest_mesh(path, "drill", unit="cm", filters=NO_SIZE).extent == pytest.approx(0.01 * 25 * 0.193, rel=0.01)


def test_mesh_with_holes_is_accepted_and_reported(tmp_path):
    mesh = _drill_mesh()
    mesh.update_faces(np.arange(len(mesh.faces)) % 97 != 0)  # punch holes
    path = _export(mesh, tmp_path / "holes.ply")
    asset = ingest_mesh(path, "drill", filters=NO_SIZE)
    assert not asset.meta["mesh"]["watertight"]
    assert asset.meta["mesh"]["boundary_edge_count"] > 0
    with pytest.raises(AssetError, match="holes.ply: not watertight"):
        ingest_mesh(path, "drill", filters=IngestFilters(file_size_mb=None, face_count=None, require_watertight=True))


def test_nan_vertices_are_rejected(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0 nan 0\nv 0 0 0.1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n")
    with pytest.raises(AssetError, match="nan.obj: 1 of 4 vertices have NaN/Inf"):
        ingest_mesh(path, "drill", filters=IngestFilters(file_size_mb=None, face_count=None))


def test_zero_byte_empty_and_non_mesh_files(tmp_path):
    zero = tmp_path / "zero.stl"
    zero.write_bytes(b"")
    empty = tmp_path / "empty.obj"
    empty.write_text("# exported with no geometry\n")
    junk = tmp_path / "junk.glb"
    junk.write_bytes(b"this is not a glTF binary" * 10)
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    off = IngestFilters(file_size_mb=None, face_count=None)
    with pytest.raises(AssetError, match=r"zero.stl: empty file \(0 bytes\)"):
        ingest_mesh(zero, "drill", filters=off)
    with pytest.raises(AssetError, match="empty.obj: (contains no triangle faces|holds no triangle mesh)"):
        ingest_mesh(empty, "drill", filters=off)
    with pytest.raises(AssetError, match="junk.glb: not a readable GLB mesh"):
        ingest_mesh(junk, "drill", filters=off)
    with pytest.raises(AssetError, match="notes.txt: unsupported file type"):
        ingest_mesh(text, "drill", filters=off)
    with pytest.raises(AssetError, match="missing.obj: file not found"):
        ingest_mesh(tmp_path / "missing.obj", "drill", filters=off)


def test_default_filters_keep_small_files_and_windows_apply_when_asked(tmp_path):
    path = _export(_drill_mesh(), tmp_path / "small.ply")  # ~0.2-0.4 MB: the paper's 1-10 MB window would refuse it
    assert IngestFilters().file_size_mb is None and IngestFilters.for_category("drill").file_size_mb is None
    assert len(ingest_mesh(path, "drill").faces) == len(_drill_mesh().faces)
    with pytest.raises(AssetError, match=r"small.ply: file size .* MB outside the filter window \[1, 10\] MB"):
        ingest_mesh(path, "drill", filters=IngestFilters(file_size_mb=(1.0, 10.0)))
    with pytest.raises(AssetError, match="small.ply: .* faces after cleaning, outside the filter window"):
        ingest_mesh(path, "drill", filters=IngestFilters(file_size_mb=None, face_count=(10, 100)))


def test_flat_and_degenerate_geometry(tmp_path):
    flat = trimesh.Trimesh([[0, 0, 0], [0.2, 0, 0], [0, 0.1, 0], [0.2, 0.1, 0]], [[0, 1, 2], [1, 3, 2]])
    with pytest.raises(AssetError, match="flat.obj: (flat geometry|degenerate geometry)"):
        ingest_mesh(_export(flat, tmp_path / "flat.obj"), "drill",
                    filters=IngestFilters(file_size_mb=None, face_count=None))
    path = tmp_path / "zero_area.obj"
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n")
    with pytest.raises(AssetError, match="zero_area.obj: every face is degenerate"):
        ingest_mesh(path, "drill", filters=IngestFilters(file_size_mb=None, face_count=None))


def test_components_all_by_default_largest_warns_and_cleaning(tmp_path):
    main = _drill_mesh()
    speck = trimesh.creation.icosphere(subdivisions=1, radius=0.005)
    speck.apply_translation([0.3, 0.3, 0.3])
    doubled = trimesh.Trimesh(np.vstack([main.vertices, speck.vertices]),
                              np.vstack([main.faces, speck.faces + len(main.vertices), main.faces[:5]]), process=False)
    path = _export(doubled, tmp_path / "two_parts.obj")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # keeping everything warns about nothing
        both = ingest_mesh(path, "drill", filters=NO_SIZE)
    assert len(both.faces) == len(main.faces) + len(speck.faces)
    assert both.meta["keep"] == "all" and both.meta["dropped_component_count"] == 0
    assert both.meta["duplicate_face_count"] == 5
    share = 100.0 * speck.area / (main.area + speck.area)
    with pytest.warns(IngestWarning, match=rf"two_parts.obj: keep=largest dropped 1 of 2 connected components, "
                                           rf"{share:.1f} % of the surface area"):
        largest = ingest_mesh(path, "drill", keep="largest", filters=NO_SIZE)
    assert largest.meta["component_count"] == 2 and largest.meta["dropped_component_count"] == 1
    assert largest.meta["dropped_area_fraction"] == pytest.approx(share / 100.0, rel=1e-4)  # OBJ: ~6 digits
    assert len(largest.faces) == len(main.faces)


def _assembly(seed: int, kind: str) -> trimesh.Trimesh:
    """A held-out-style mesh in millimetres: primitives concatenated as they are (overlapping, never unioned)."""
    rng = np.random.default_rng(seed)
    body = trimesh.creation.box((200.0, 60.0, 40.0))
    handle = trimesh.creation.cylinder(radius=18.0, height=120.0, sections=16 if kind == "small" else 48)
    handle.apply_translation((-40.0, 0.0, -70.0))  # overlaps the body
    trigger = trimesh.creation.box((14.0, 10.0, 30.0))
    trigger.apply_translation((-15.0, 0.0, -30.0))  # crosses the body's underside
    parts = [body, handle, trigger]
    if kind == "large":
        for k in range(2):  # buttons sunk halfway into the body
            button = trimesh.creation.icosphere(subdivisions=3, radius=9.0)
            button.apply_translation((-60.0 + 50.0 * k, 0.0, 20.0))
            parts.append(button)
    mesh = trimesh.util.concatenate(parts)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(rng.uniform(0, np.pi), rng.normal(size=3)))
    return mesh


@pytest.mark.parametrize("kind", ["small", "large"])
def test_held_out_style_assemblies_ingest_whole_with_default_flags(tmp_path, kind):
    mesh = _assembly(3, kind)
    path = tmp_path / f"{kind}.stl"
    mesh.export(str(path))
    size = path.stat().st_size
    assert (4_000 < size < 5_000) if kind == "small" else (100_000 < size < 150_000), size
    asset = ingest_mesh(path, "drill")  # every default: no size window, all components, unit detected
    assert len(asset.faces) == len(mesh.faces) and asset.meta["dropped_component_count"] == 0
    assert asset.meta["unit"] == "mm"
    np.testing.assert_allclose(asset.meta["mesh"]["area"], mesh.area * 1e-6, rtol=1e-6)  # STL: float32
    report = asset.meta["mesh"]
    assert report["closed"] and report["component_count"] == len(mesh.split(only_watertight=False))
    assert report["components_overlap"] is True and report["watertight"] is False  # honest: not one solid
    with pytest.raises(AssetError, match=f"{kind}.stl: not watertight .*overlapping components: True"):
        ingest_mesh(path, "drill", filters=IngestFilters(require_watertight=True))


def test_overlap_report_separates_touching_nested_and_open_components():
    a = trimesh.creation.box((1.0, 1.0, 1.0))
    apart, touching, overlapping = a.copy(), a.copy(), a.copy()
    apart.apply_translation((2.0, 0.0, 0.0))
    touching.apply_translation((1.0, 0.0, 0.0))
    overlapping.apply_translation((0.5, 0.0, 0.0))
    inner = trimesh.creation.box((0.5, 0.5, 0.5))
    for other, overlap in ((apart, False), (touching, False), (overlapping, True), (inner, True)):
        mesh = trimesh.util.concatenate([a, other])
        report = mesh_report(mesh.vertices, mesh.faces)
        assert report["component_count"] == 2 and report["components_overlap"] is overlap
        assert report["watertight"] is (not overlap) and report["closed"]
    holed = trimesh.Trimesh(overlapping.vertices, overlapping.faces[1:])
    mesh = trimesh.util.concatenate([a, holed])
    report = mesh_report(mesh.vertices, mesh.faces)
    assert report["components_overlap"] is None and not report["watertight"] and not report["closed"]


def test_raw_to_canonical_maps_the_file_onto_the_asset(tmp_path):
    mesh = _assembly(5, "large")
    path = tmp_path / "posed.stl"
    mesh.export(str(path))
    asset = ingest_mesh(path, "drill")
    matrix = asset.raw_to_canonical
    assert matrix.shape == (4, 4) and matrix.dtype == np.float64
    np.testing.assert_allclose(matrix[3], [0, 0, 0, 1])
    rotation = matrix[:3, :3] / asset.meta["unit_factor"]
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    raw = trimesh.load(str(path), force="mesh", process=False)
    mapped = apply_transform(np.asarray(raw.vertices, np.float64), matrix)
    distance, _ = cKDTree(mapped).query(asset.vertices)
    assert distance.max() < 1e-12 and cKDTree(asset.vertices).query(mapped)[0].max() < 1e-12
    scaled = asset.scaled(0.25)
    distance, _ = cKDTree(apply_transform(np.asarray(raw.vertices), scaled.raw_to_canonical)).query(scaled.vertices)
    assert distance.max() < 1e-12
    assert np.array_equal(generate("drill", 2).raw_to_canonical, np.eye(4))  # procedural: made in its frame


def test_inverted_mesh_is_turned_outward(tmp_path):
    mesh = _drill_mesh()
    inverted = trimesh.Trimesh(mesh.vertices, mesh.faces[:, ::-1], process=False)
    asset = ingest_mesh(_export(inverted, tmp_path / "inside_out.ply"), "drill", filters=NO_SIZE)
    assert asset.meta["inverted_fixed"] and asset.meta["mesh"]["volume"] > 0


def test_canonical_frame_ignores_input_pose(tmp_path):
    asset = generate("stapler", 4)
    rng = np.random.default_rng(0)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    moved = asset.vertices @ q.T + np.array([0.5, -1.0, 2.0])
    canonical = apply_transform(moved, canonical_transform(moved, asset.faces))
    np.testing.assert_allclose(canonical, asset.vertices, atol=1e-6)
    # Through a file (GLB scene) as well.
    glb = _export(trimesh.Trimesh(moved, asset.faces, process=False), tmp_path / "posed.glb")
    ingested = ingest_mesh(glb, "stapler", filters=NO_SIZE)
    np.testing.assert_allclose(np.sort(ingested.vertices, axis=0), np.sort(asset.vertices, axis=0), atol=1e-5)


def test_batch_collects_every_rejection(tmp_path):
    good = _export(_drill_mesh(1000.0), tmp_path / "good.stl")
    (tmp_path / "zero.obj").write_bytes(b"")
    (tmp_path / "junk.ply").write_bytes(b"garbage" * 20)
    (tmp_path / "again").mkdir()
    _export(_drill_mesh(1000.0), tmp_path / "again" / "good.stl")
    assets, rejected = ingest_paths([good, tmp_path / "zero.obj", tmp_path / "junk.ply", tmp_path / "again"],
                                    "drill", filters=NO_SIZE)
    assert [a.name for a in assets] == ["drill_good", "drill_good_2"]
    assert [r.path.rsplit("/", 1)[-1] for r in rejected] == ["zero.obj", "junk.ply"]
    assert "0 bytes" in rejected[0].reason and "not a readable PLY" in rejected[1].reason
