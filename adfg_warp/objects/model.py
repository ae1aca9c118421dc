"""ObjectModel: the static device arrays of many objects (meshes, surface samples, affordance sets, COM, SDF grids).

Built once from ``ObjectAsset`` records (each object *at one scale* is one entry); grasps name their entry by index
(``grasp_object [B] int32``). Array names and layouts are the contract of docs/conventions.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import warp as wp

from adfg_warp.device import init_warp
from adfg_warp.errors import AssetError
from adfg_warp.kernels import sdf as sdf_kernels
from adfg_warp.objects.asset import ObjectAsset, PartLabel


@dataclass
class ObjectModel:
    """Flat device arrays of ``object_count`` objects; build with :meth:`ObjectModel.build`."""

    device: str
    """Warp device alias the arrays live on."""
    names: list[str]
    """Object names, shape [O]."""
    object_count: int
    """Number of object entries O."""
    meshes: list[wp.Mesh]
    """The ``wp.Mesh`` per object (kept alive here; built with ``support_winding_number=True``)."""
    mesh_id: wp.array
    """``wp.Mesh.id`` per object, shape [O], uint64."""
    point_offsets: wp.array
    """CSR offsets of the surface samples, shape [O+1], int32."""
    points: wp.array
    """Area-weighted surface samples [m], shape [N], vec3."""
    normals: wp.array
    """Outward unit face normals of the samples, shape [N], vec3."""
    point_label: wp.array
    """:class:`PartLabel` per sample, shape [N], int32."""
    func_offsets: wp.array
    """CSR offsets of the functional samples (label FUNCTIONAL), shape [O+1], int32."""
    func_points: wp.array
    """Functional-part samples [m], shape [Nf], vec3."""
    func_normals: wp.array
    """Outward normals of the functional samples, shape [Nf], vec3."""
    grasp_offsets: wp.array
    """CSR offsets of the grasping-part samples (label GRASP), shape [O+1], int32."""
    grasp_points: wp.array
    """Grasping-part samples [m], shape [Ng], vec3."""
    com: wp.array
    """Centre of mass of the uniform-density solid [m] (surface centroid when not watertight), shape [O], vec3."""
    extent: wp.array
    """OBB largest extent [m], shape [O], float."""
    sdf_res: int
    """Samples per axis of every object's dense SDF grid."""
    sdf_origin: wp.array
    """Position [m] of grid sample (0, 0, 0) per object, shape [O], vec3."""
    sdf_cell: wp.array
    """Grid spacing [m] per object, shape [O], float."""
    sdf_values: wp.array
    """Signed distance [m] (negative inside, winding-number sign), shape [O·res³], index ``o·res³+(i·res+j)·res+k``."""
    cell_res: int
    """Cells per axis of the per-object point grid used to cull hand-primitive SDF queries."""
    cell_size: wp.array
    """Point-grid cell size [m] per object, shape [O], float (the grid starts at ``sdf_origin``)."""
    cell_offsets: wp.array
    """CSR offsets of point indices per cell, shape [O·cell_res³+1], int32 (cell ``o·G³+(i·G+j)·G+k``)."""
    cell_points: wp.array
    """Indices into ``points`` sorted by cell, shape [N], int32."""
    host: dict[str, np.ndarray] = field(default_factory=dict)
    """Host copies of the small CSR offset arrays and per-object scalars (for input checks without a sync)."""
    watertight: list[bool] = field(default_factory=list)
    """Whether each mesh is closed and consistently oriented (decides the COM method)."""

    @classmethod
    def build(
        cls,
        assets: list[ObjectAsset],
        device: str,
        *,
        point_count: int = 2048,
        sdf_res: int = 64,
        seed: int = 0,
        cell_res: int = 16,
        pad_fraction: float = 0.1,
        affordance_point_count: int = 0,
        bases: list[ObjectBase | None] | None = None,
    ) -> ObjectModel:
        """Build the device model of ``assets`` on ``device``.

        Args:
            assets: labelled meshes in their canonical frames [m]; ``face_labels`` may be ``None`` (all OTHER).
            device: Warp device alias.
            point_count: surface samples per object (area-weighted, deterministic by ``seed``).
            sdf_res: samples per axis of each dense SDF grid (≥ 4).
            seed: sampling seed; object ``o`` uses the stream ``(seed, o)``.
            cell_res: cells per axis of the culling point grid.
            pad_fraction: grid padding on each side as a fraction of the object's largest side (plus 3 cells).
            affordance_point_count: when > 0, the functional and grasping sets are sampled separately on their own
                faces with this many points each (dense sets for the Chamfer terms and d_F / d_G, independent of
                how small a part is); when 0 they are the labelled subsets of the surface samples.
            bases: optional, one entry per asset: ``None`` (compute everything) or the :class:`ObjectBase` of the
                asset's unscaled mesh (:meth:`base_of`). A uniformly scaled mesh has uniformly scaled samples,
                centre of mass and SDF, so the asset (``meta["scale_factor"]`` times its base) reuses them: only its
                ``wp.Mesh`` is built. Every scale derived from the same base gives the same arrays whatever order
                the scales are built in.
        """
        if not assets:
            raise AssetError("ObjectModel.build: empty asset list; pass at least one ObjectAsset")
        if sdf_res < 4:
            raise AssetError(f"ObjectModel.build: sdf_res={sdf_res} is too small; use ≥ 4 (64 is the default)")
        if point_count < 1:
            raise AssetError(f"ObjectModel.build: point_count={point_count}; use ≥ 1")
        if cell_res < 1:
            raise AssetError(f"ObjectModel.build: cell_res={cell_res}; use ≥ 1")
        init_warp()
        meshes, pts, nrm, lab, coms, exts, origins, cells, tight = [], [], [], [], [], [], [], [], []
        if bases is not None and len(bases) != len(assets):
            raise AssetError(f"ObjectModel.build: {len(bases)} bases for {len(assets)} assets; one per asset")
        func_parts, grasp_parts, grids = [], [], []
        for o, asset in enumerate(assets):
            verts, faces, labels = _check_asset(asset)
            mesh = wp.Mesh(
                points=wp.array(verts.astype(np.float32), dtype=wp.vec3, device=device),
                indices=wp.array(faces.astype(np.int32).reshape(-1), dtype=wp.int32, device=device),
                support_winding_number=True,
            )
            meshes.append(mesh)
            exts.append(asset.extent)
            base = bases[o] if bases is not None else None
            if base is not None:
                f = base.factor_of(asset, sdf_res=sdf_res, point_count=point_count,
                                   affordance_point_count=affordance_point_count)
                pts.append(base.points * f)
                nrm.append(base.normals)
                lab.append(base.labels)
                tight.append(base.watertight)
                coms.append(base.com * f)
                origins.append(base.grid_origin * f)
                cells.append(base.grid_cell * f)
                grids.append(base.grid_values * np.float32(f))
                func_parts.append((base.func_points * f, base.func_normals))
                grasp_parts.append((base.grasp_points * f, base.grasp_normals))
                continue
            p, n, l = sample_surface(verts, faces, labels, point_count, seed=seed, stream=o)
            pts.append(p)
            nrm.append(n)
            lab.append(l)
            closed = is_watertight(faces)
            tight.append(closed)
            coms.append(center_of_mass(verts, faces, closed))
            lo, hi = verts.min(axis=0), verts.max(axis=0)
            side = float(np.max(hi - lo))
            total = side * (1.0 + 2.0 * pad_fraction) + 6.0 * side / (sdf_res - 1)
            origins.append((lo + hi) * 0.5 - 0.5 * total)
            cells.append(total / (sdf_res - 1))
            grids.append(None)
            if affordance_point_count > 0:
                func_parts.append(_part_samples(verts, faces, labels, int(PartLabel.FUNCTIONAL), affordance_point_count,
                                                seed=seed, stream=len(assets) * int(PartLabel.FUNCTIONAL) + o))
                grasp_parts.append(_part_samples(verts, faces, labels, int(PartLabel.GRASP), affordance_point_count,
                                                 seed=seed, stream=len(assets) * int(PartLabel.GRASP) + o))

        points = np.concatenate(pts).astype(np.float32)
        normals = np.concatenate(nrm).astype(np.float32)
        labels_all = np.concatenate(lab).astype(np.int32)
        counts = np.array([len(p) for p in pts])
        point_offsets = _offsets(counts)
        obj_of_point = np.repeat(np.arange(len(assets)), counts)
        if affordance_point_count > 0:
            def csr(parts):
                return (np.concatenate([p for p, _ in parts]).reshape(-1, 3),
                        np.concatenate([n for _, n in parts]).reshape(-1, 3),
                        _offsets(np.array([len(p) for p, _ in parts])))

            func_points_np, func_normals_np, func_offsets = csr(func_parts)
            grasp_points_np, _, grasp_offsets = csr(grasp_parts)
        else:
            func_sel = labels_all == int(PartLabel.FUNCTIONAL)
            grasp_sel = labels_all == int(PartLabel.GRASP)
            func_offsets = _offsets(np.bincount(obj_of_point[func_sel], minlength=len(assets)))
            grasp_offsets = _offsets(np.bincount(obj_of_point[grasp_sel], minlength=len(assets)))
            func_points_np, func_normals_np = points[func_sel], normals[func_sel]
            grasp_points_np = points[grasp_sel]
        origins_np = np.asarray(origins, dtype=np.float32)
        cells_np = np.asarray(cells, dtype=np.float32)

        values = wp.zeros(len(assets) * sdf_res**3, dtype=float, device=device)
        for o, mesh in enumerate(meshes):
            if grids[o] is not None:
                wp.copy(values, wp.array(grids[o], dtype=float, device=device), dest_offset=o * sdf_res**3)
                continue
            total = float(cells_np[o]) * (sdf_res - 1)
            wp.launch(
                sdf_kernels.build_grid_kernel,
                dim=(sdf_res, sdf_res, sdf_res),
                inputs=[mesh.id, wp.vec3(*origins_np[o]), float(cells_np[o]), sdf_res, o * sdf_res**3, 2.0 * total],
                outputs=[values],
                device=device,
            )

        cell_size_np = (cells_np * (sdf_res - 1) / cell_res).astype(np.float32)
        ijk = np.floor((points - origins_np[obj_of_point]) / cell_size_np[obj_of_point, None]).astype(np.int64)
        ijk = np.clip(ijk, 0, cell_res - 1)
        cid = obj_of_point * cell_res**3 + (ijk[:, 0] * cell_res + ijk[:, 1]) * cell_res + ijk[:, 2]
        order = np.argsort(cid, kind="stable").astype(np.int32)
        cell_offsets = _offsets(np.bincount(cid, minlength=len(assets) * cell_res**3))

        def arr(a, dtype):
            return wp.array(a, dtype=dtype, device=device)

        model = cls(
            device=device,
            names=[a.name for a in assets],
            object_count=len(assets),
            meshes=meshes,
            mesh_id=arr(np.array([m.id for m in meshes], dtype=np.uint64), wp.uint64),
            point_offsets=arr(point_offsets, wp.int32),
            points=arr(points, wp.vec3),
            normals=arr(normals, wp.vec3),
            point_label=arr(labels_all, wp.int32),
            func_offsets=arr(func_offsets, wp.int32),
            func_points=arr(_nonempty(func_points_np.astype(np.float32)), wp.vec3),
            func_normals=arr(_nonempty(func_normals_np.astype(np.float32)), wp.vec3),
            grasp_offsets=arr(grasp_offsets, wp.int32),
            grasp_points=arr(_nonempty(grasp_points_np.astype(np.float32)), wp.vec3),
            com=arr(np.asarray(coms, dtype=np.float32), wp.vec3),
            extent=arr(np.asarray(exts, dtype=np.float32), float),
            sdf_res=sdf_res,
            sdf_origin=arr(origins_np, wp.vec3),
            sdf_cell=arr(cells_np, float),
            sdf_values=values,
            cell_res=cell_res,
            cell_size=arr(cell_size_np, float),
            cell_offsets=arr(cell_offsets, wp.int32),
            cell_points=arr(order, wp.int32),
            watertight=tight,
        )
        model.host = {
            "point_offsets": point_offsets,
            "func_offsets": func_offsets,
            "grasp_offsets": grasp_offsets,
            "extent": np.asarray(exts, dtype=np.float64),
            "sdf_origin": origins_np,
            "sdf_cell": cells_np,
            "com": np.asarray(coms, dtype=np.float64),
        }
        return model

    @classmethod
    def base_of(cls, asset: ObjectAsset, device: str, *, point_count: int = 2048, sdf_res: int = 64,
                affordance_point_count: int = 0, seed: int = 0) -> ObjectBase:
        """The :class:`ObjectBase` of an unscaled asset (its samples, centre of mass and SDF grid on the host)."""
        model = cls.build([asset], device, point_count=point_count, sdf_res=sdf_res, seed=seed,
                          affordance_point_count=affordance_point_count)
        n = sdf_res**3
        h = model.host
        func_n = model.func_normals.numpy()
        grasp = model.grasp_points.numpy()
        return ObjectBase(
            name=asset.name, extent=asset.extent, sdf_res=sdf_res, point_count=point_count,
            affordance_point_count=affordance_point_count,
            points=model.points.numpy(), normals=model.normals.numpy(), labels=model.point_label.numpy(),
            watertight=model.watertight[0], com=h["com"][0].copy(),
            grid_values=model.sdf_values.numpy()[:n].copy(), grid_origin=h["sdf_origin"][0].astype(np.float64),
            grid_cell=float(h["sdf_cell"][0]),
            func_points=model.func_points.numpy()[:int(h["func_offsets"][1])],
            func_normals=func_n[:int(h["func_offsets"][1])],
            grasp_points=grasp[:int(h["grasp_offsets"][1])],
            grasp_normals=np.zeros((int(h["grasp_offsets"][1]), 3), np.float32),
            axes=_axes_of(asset),
        )

    def set_sizes(self, name: str) -> np.ndarray:
        """Per-object size of the affordance set ``"func"`` or ``"grasp"``, shape [O] (host)."""
        off = self.host[f"{name}_offsets"]
        return np.diff(off)


@dataclass(frozen=True)
class ObjectBase:
    """Host data of one object at its stored size, reused for every scale of it (``ObjectModel.build(bases=)``)."""

    name: str
    extent: float
    """OBB max extent of the unscaled mesh [m]."""
    sdf_res: int
    point_count: int
    affordance_point_count: int
    points: np.ndarray
    """Surface samples [N, 3] [m]; ``normals`` [N, 3], ``labels`` [N] go with them."""
    normals: np.ndarray
    labels: np.ndarray
    watertight: bool
    com: np.ndarray
    grid_values: np.ndarray
    """SDF grid [res³] [m]; node (i, j, k) at ``grid_origin + grid_cell · (i, j, k)``."""
    grid_origin: np.ndarray
    grid_cell: float
    func_points: np.ndarray
    func_normals: np.ndarray
    grasp_points: np.ndarray
    grasp_normals: np.ndarray
    axes: tuple | None = None
    """``(gf [3], fa [3], functional centroid [3], grasping centroid [3])`` of a labelled asset (see
    ``objects.frame.part_axes``), ``None`` when it has no functional or grasping faces."""

    def factor_of(self, asset: ObjectAsset, *, sdf_res: int, point_count: int, affordance_point_count: int) -> float:
        """The scale factor of ``asset`` relative to this base; raises when the asset is not a scaled copy of it
        or the build settings differ."""
        if asset.name != self.name:
            raise AssetError(f"ObjectModel.build: base {self.name!r} given for asset {asset.name!r}")
        if (sdf_res, point_count, affordance_point_count) != (self.sdf_res, self.point_count,
                                                                self.affordance_point_count):
            raise AssetError(f"ObjectModel.build: base {self.name!r} was built with sdf_res/point_count/"
                             f"affordance_point_count {self.sdf_res}/{self.point_count}/{self.affordance_point_count}, "
                             f"not {sdf_res}/{point_count}/{affordance_point_count}")
        f = float(asset.meta.get("scale_factor", 1.0))
        if abs(asset.extent - f * self.extent) > 1e-6 * max(asset.extent, 1e-9):
            raise AssetError(f"ObjectModel.build: asset {asset.name!r} (extent {asset.extent:.6g} m) is not its base "
                             f"(extent {self.extent:.6g} m) scaled by meta['scale_factor'] = {f:.6g}")
        return f


def _axes_of(asset: ObjectAsset) -> tuple | None:
    from adfg_warp.objects.frame import face_areas_normals, part_axes

    labels = asset.face_labels
    if labels is None or not np.any(labels == PartLabel.FUNCTIONAL) or not np.any(labels == PartLabel.GRASP):
        return None
    gf, fa = part_axes(asset)
    areas, _, centroids = face_areas_normals(asset.vertices, asset.faces)
    centre = [np.average(centroids[labels == lab], axis=0, weights=areas[labels == lab])
              for lab in (PartLabel.FUNCTIONAL, PartLabel.GRASP)]
    return gf, fa, centre[0], centre[1]


def _offsets(counts: np.ndarray) -> np.ndarray:
    out = np.zeros(len(counts) + 1, dtype=np.int32)
    np.cumsum(counts, out=out[1:])
    return out


def _nonempty(a: np.ndarray) -> np.ndarray:
    # Warp arrays of length 0 are legal, but keep one dummy row so kernels always get a valid pointer.
    return a if len(a) else np.zeros((1, 3), dtype=np.float32)


def _check_asset(asset: ObjectAsset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    verts = np.asarray(asset.vertices, dtype=np.float64)
    faces = np.asarray(asset.faces)
    where = f"ObjectAsset {asset.name!r} ({asset.source})"
    if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) < 3:
        raise AssetError(f"{where}: vertices must have shape [V≥3, 3], got {verts.shape}")
    if not np.all(np.isfinite(verts)):
        raise AssetError(f"{where}: vertices contain NaN/inf; clean the mesh before building the ObjectModel")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) < 1:
        raise AssetError(f"{where}: faces must have shape [F≥1, 3], got {faces.shape}")
    if faces.min() < 0 or faces.max() >= len(verts):
        raise AssetError(f"{where}: face indices out of range [0, {len(verts) - 1}]")
    if asset.face_labels is None:
        labels = np.zeros(len(faces), dtype=np.int32)
    else:
        labels = np.asarray(asset.face_labels).astype(np.int32)
        if labels.shape != (len(faces),):
            raise AssetError(f"{where}: face_labels shape {labels.shape} != ({len(faces)},); one label per face")
        if labels.min() < 0 or labels.max() > int(max(PartLabel)):
            raise AssetError(f"{where}: face_labels must be PartLabel values 0..{int(max(PartLabel))}")
    area = triangle_areas(verts, faces)
    if not np.any(area > 0.0):
        raise AssetError(f"{where}: every face is degenerate (zero area); the mesh has no surface to sample")
    return verts, faces.astype(np.int64), labels


def triangle_areas(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area [m²] of each triangle, shape [F]."""
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def sample_surface(
    verts: np.ndarray, faces: np.ndarray, labels: np.ndarray, count: int, *, seed: int, stream: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Area-weighted surface samples: points [count, 3] [m], outward face normals [count, 3], labels [count].

    Deterministic for a given ``(seed, stream)``; degenerate (zero-area) faces are never chosen.
    """
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(stream)]))
    area = triangle_areas(verts, faces)
    face = rng.choice(len(faces), size=count, p=area / area.sum())
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    w0, w1, w2 = 1.0 - s, s * (1.0 - r2), s * r2
    a, b, c = verts[faces[face, 0]], verts[faces[face, 1]], verts[faces[face, 2]]
    p = w0[:, None] * a + w1[:, None] * b + w2[:, None] * c
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return p, n, labels[face]


def _part_samples(verts: np.ndarray, faces: np.ndarray, labels: np.ndarray, label: int, count: int, *, seed: int,
                  stream: int) -> tuple[np.ndarray, np.ndarray]:
    """``count`` area-weighted samples (points, outward normals) on the faces labelled ``label``; empty when the
    object has no such face (the energy then reports the empty set)."""
    sel = np.flatnonzero(labels == label)
    if len(sel) == 0 or triangle_areas(verts, faces[sel]).sum() <= 0.0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    p, n, _ = sample_surface(verts, faces[sel], labels[sel], count, seed=seed, stream=stream)
    return p, n


def is_watertight(faces: np.ndarray) -> bool:
    """True when every directed edge appears once and its reverse once (closed, consistently oriented)."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    n = int(faces.max()) + 1
    key = e[:, 0] * n + e[:, 1]
    rev = e[:, 1] * n + e[:, 0]
    if len(np.unique(key)) != len(key):
        return False
    return bool(np.all(np.isin(rev, key)))


def center_of_mass(verts: np.ndarray, faces: np.ndarray, closed: bool) -> np.ndarray:
    """COM [m] of the uniform solid (signed tetrahedra) when ``closed``, else the area-weighted surface centroid."""
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    if closed:
        vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
        total = vol.sum()
        if abs(total) > 1e-12 * max(1.0, float(np.ptp(verts)) ** 3):
            return ((a + b + c) / 4.0 * vol[:, None]).sum(axis=0) / total
    area = triangle_areas(verts, faces)
    return ((a + b + c) / 3.0 * area[:, None]).sum(axis=0) / area.sum()
