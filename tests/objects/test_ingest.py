"""Ingestion: units, holes, NaNs, empty and non-mesh files, filters, components, canonical frame, batches."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from adfg_warp.errors import AssetError
from adfg_warp.objects.frame import apply_transform, canonical_transform
from adfg_warp.objects.generators import generate
from adfg_warp.objects.ingest import IngestFilters, ingest_mesh, ingest_paths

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


def test_default_filters_reject_small_files_and_face_counts(tmp_path):
    path = _export(_drill_mesh(), tmp_path / "small.ply")  # ~0.2-0.4 MB, below the 1 MB default
    with pytest.raises(AssetError, match=r"small.ply: file size .* MB outside the filter window \[1, 10\] MB"):
        ingest_mesh(path, "drill")
    with pytest.raises(AssetError, match="small.ply: .* faces after cleaning, outside the filter window"):
        ingest_mesh(path, "drill", filters=IngestFilters(file_size_mb=None, face_count=(10, 100)))


def test_flat_and_degenerate_geometry(tmp_path):
    flat = trimesh.Trimesh([[0, 0, 0], [0.2, 0, 0], [0, 0.1, 0], [0.2, 0.1, 0]], [[0, 1, 2], [1, 3, 2]])
    with pytest.raises(AssetError, match="flat.obj: (flat geometry|degenerate geometry)"):
        ingest_mesh(_export(flat, tmp_path / "flat.obj"), "drill", filters=IngestFilters(file_size_mb=None, face_count=None))
    path = tmp_path / "zero_area.obj"
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n")
    with pytest.raises(AssetError, match="zero_area.obj: every face is degenerate"):
        ingest_mesh(path, "drill", filters=IngestFilters(file_size_mb=None, face_count=None))


def test_components_largest_or_all_and_cleaning(tmp_path):
    main = _drill_mesh()
    speck = trimesh.creation.icosphere(subdivisions=1, radius=0.005)
    speck.apply_translation([0.3, 0.3, 0.3])
    doubled = trimesh.Trimesh(np.vstack([main.vertices, speck.vertices]),
                              np.vstack([main.faces, speck.faces + len(main.vertices), main.faces[:5]]), process=False)
    path = _export(doubled, tmp_path / "two_parts.obj")
    largest = ingest_mesh(path, "drill", filters=NO_SIZE)
    assert largest.meta["component_count"] == 2 and largest.meta["dropped_component_count"] == 1
    assert largest.meta["duplicate_face_count"] == 5
    assert len(largest.faces) == len(main.faces)
    both = ingest_mesh(path, "drill", keep="all", filters=NO_SIZE)
    assert len(both.faces) == len(main.faces) + len(speck.faces)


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
