"""Synthetic objects, hands and batches shared by the kernel tests (tiny sizes, deterministic by seed)."""

from __future__ import annotations

import numpy as np
import trimesh
import warp as wp
from adfg_warp.kernels.enums import PrimType

from adfg_warp.energy import HandBatch, HandGeometry
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.model import ObjectModel

SPHERE_RADIUS = 0.04
BOX_HALF = np.array([0.05, 0.03, 0.02])


def label_by_axis(vertices: np.ndarray, faces: np.ndarray, axis: int) -> np.ndarray:
    """FUNCTIONAL where the face centroid's coordinate > 30 % of the max, GRASP where < 0, else OTHER."""
    c = vertices[faces].mean(axis=1)[:, axis]
    labels = np.full(len(faces), int(PartLabel.OTHER), dtype=np.int8)
    labels[c > 0.3 * vertices[:, axis].max()] = int(PartLabel.FUNCTIONAL)
    labels[c < 0.0] = int(PartLabel.GRASP)
    return labels


def sphere_asset(radius: float = SPHERE_RADIUS, subdivisions: int = 3) -> ObjectAsset:
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    v, f = np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)
    return ObjectAsset("sphere", "test", v, f, label_by_axis(v, f, 2))


def box_asset(half=BOX_HALF) -> ObjectAsset:
    m = trimesh.creation.box(extents=2.0 * np.asarray(half))
    m = m.subdivide().subdivide()
    v, f = np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)
    return ObjectAsset("box", "test", v, f, label_by_axis(v, f, 0))


def open_sphere_asset(hole_faces: int = 6) -> ObjectAsset:
    """Icosphere with the faces nearest +z removed (a mesh with a hole, not watertight)."""
    base = sphere_asset()
    c = base.vertices[base.faces].mean(axis=1)
    keep = np.argsort(-c[:, 2])[hole_faces:]
    keep.sort()
    return ObjectAsset("open_sphere", "test", base.vertices, base.faces[keep], base.face_labels[keep])


def build_objects(device: str, *, point_count: int = 192, sdf_res: int = 24, seed: int = 0) -> ObjectModel:
    return ObjectModel.build([sphere_asset(), box_asset()], device, point_count=point_count, sdf_res=sdf_res,
                             seed=seed, cell_res=8)


# ------------------------------------------------------------------------------------------------ a toy hand
LINK_COUNT = 4
PRIM_LINK = np.array([0, 1, 2, 3, 3])
PRIM_TYPE = np.array([PrimType.SPHERE, PrimType.CAPSULE, PrimType.CAPSULE, PrimType.BOX, PrimType.SPHERE])
PRIM_SIZE = np.array([[0.02, 0, 0], [0.012, 0.02, 0], [0.01, 0.015, 0], [0.015, 0.01, 0.012], [0.01, 0, 0]])
PRIM_PAIR = np.array([[0, 2], [0, 3], [1, 3], [1, 4], [2, 4]])
SURFACE_PER_LINK = 12
ANCHOR_FUNC_OFFSETS = np.array([0, 3, 7])
ANCHOR_GRASP_COUNT = 6
CONTACT_COUNT = 5


def random_quat(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def prim_X_link(seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    X = np.zeros((len(PRIM_LINK), 7))
    X[:, :3] = rng.uniform(-0.01, 0.01, size=(len(PRIM_LINK), 3))
    X[:, 3:] = random_quat(rng, len(PRIM_LINK))
    return X


def build_hand(device: str) -> HandGeometry:
    surface_link = np.repeat(np.arange(LINK_COUNT), SURFACE_PER_LINK)
    return HandGeometry.from_arrays(
        link_count=LINK_COUNT, prim_link=PRIM_LINK, prim_type=PRIM_TYPE, prim_X_link=prim_X_link(),
        prim_size=PRIM_SIZE, prim_pair=PRIM_PAIR, surface_link=surface_link,
        anchor_func_offsets=ANCHOR_FUNC_OFFSETS, anchor_grasp_count=ANCHOR_GRASP_COUNT,
        contact_count=CONTACT_COUNT, device=device,
    )


def batch_arrays(grasp_object, seed: int = 0, spread: float = 0.05) -> dict[str, np.ndarray]:
    """Host arrays of a random batch: links clustered near the object so that terms are active."""
    rng = np.random.default_rng(seed)
    g = np.asarray(grasp_object, dtype=np.int32)
    B = len(g)
    link = np.zeros((B, LINK_COUNT, 7))
    centre = rng.uniform(-0.02, 0.02, size=(B, 1, 3)) + np.array([0.0, 0.0, 0.03])
    link[:, :, :3] = centre + rng.uniform(-0.025, 0.025, size=(B, LINK_COUNT, 3))
    link[:, :, 3:] = random_quat(rng, B * LINK_COUNT).reshape(B, LINK_COUNT, 4)
    P = LINK_COUNT * SURFACE_PER_LINK
    surface = link[:, np.repeat(np.arange(LINK_COUNT), SURFACE_PER_LINK), :3] + rng.normal(0, 0.012, size=(B, P, 3))
    return {
        "grasp_object": g,
        "surface_points": surface,
        "link_X_world": link,
        "anchor_func": rng.uniform(-spread, spread, size=(B, ANCHOR_FUNC_OFFSETS[-1], 3)),
        "anchor_grasp": rng.uniform(-spread, spread, size=(B, ANCHOR_GRASP_COUNT, 3)),
        "contact_points": rng.uniform(-spread, spread, size=(B, CONTACT_COUNT, 3)),
        "grasp_finger": (np.arange(B) % (len(ANCHOR_FUNC_OFFSETS) - 1)).astype(np.int32),
    }


def to_batch(arrays: dict[str, np.ndarray], device: str, requires_grad: bool = True) -> HandBatch:
    kinds = {"surface_points": wp.vec3, "link_X_world": wp.transform, "anchor_func": wp.vec3,
             "anchor_grasp": wp.vec3, "contact_points": wp.vec3}
    out = {}
    for name, a in arrays.items():
        if name in kinds:
            out[name] = wp.array(a.astype(np.float32), dtype=kinds[name], device=device, requires_grad=requires_grad)
        else:
            out[name] = wp.array(a.astype(np.int32), dtype=wp.int32, device=device)
    return HandBatch(**out)


def torch_hand() -> dict:
    import torch

    return {
        "prim_link": torch.as_tensor(PRIM_LINK), "prim_type": torch.as_tensor(PRIM_TYPE),
        "prim_X_link": torch.as_tensor(prim_X_link(), dtype=torch.float64),
        "prim_size": torch.as_tensor(PRIM_SIZE, dtype=torch.float64), "prim_pair": torch.as_tensor(PRIM_PAIR),
        "surface_link": torch.as_tensor(np.repeat(np.arange(LINK_COUNT), SURFACE_PER_LINK)),
        "anchor_func_offsets": torch.as_tensor(ANCHOR_FUNC_OFFSETS),
    }


def torch_batch(arrays: dict[str, np.ndarray]) -> dict:
    import torch

    out = {}
    for k, v in arrays.items():
        out[k] = torch.as_tensor(v) if v.dtype.kind == "i" else torch.as_tensor(v.astype(np.float32).astype(np.float64))
    return out


def tape_grad(energy, batch, term: str, field: str) -> np.ndarray:
    """Tape gradient of Σ_b values[term][b] w.r.t. ``batch.<field>`` (host, float64, flattened per grasp)."""
    arr = getattr(batch, field)
    arr.grad.zero_()
    tape = wp.Tape()
    with tape:
        energy.evaluate(batch, check=False)
    tape.backward(grads={energy.values[term]: wp.ones(batch.grasp_count, dtype=float, device=energy.device)})
    g = arr.grad.numpy().astype(np.float64).reshape(-1)
    tape.zero()
    return g


def fd_grad(energy, batch, term: str, field: str, indices, h: float = 2e-4) -> np.ndarray:
    """Central finite differences of Σ_b values[term][b] at flat entries ``indices`` of ``batch.<field>``."""
    arr = getattr(batch, field)
    base = arr.numpy().copy()
    flat_shape = base.shape
    out = []
    for idx in indices:
        vals = []
        for sgn in (1.0, -1.0):
            x = base.reshape(-1).astype(np.float64).copy()
            x[idx] += sgn * h
            arr.assign(x.astype(np.float32).reshape(flat_shape))
            energy.evaluate(batch, check=False)
            vals.append(energy.values[term].numpy().astype(np.float64).sum())
        out.append((vals[0] - vals[1]) / (2.0 * h))
    arr.assign(base)
    return np.array(out)


def check_gradient(energy, batch, term: str, field: str, *, count: int = 8, seed: int = 0, h: float = 5e-5,
                   rtol: float = 0.05, atol: float = 2e-3) -> None:
    """Tape vs central FD on the largest-gradient entries plus random ones; asserts closeness."""
    g = tape_grad(energy, batch, term, field)
    assert np.all(np.isfinite(g)), f"{term}/{field}: non-finite tape gradient"
    assert np.abs(g).max() > 0, f"{term}/{field}: gradient is identically zero (inactive test case)"
    rng = np.random.default_rng(seed)
    top = np.argsort(-np.abs(g))[: count // 2]
    idx = np.unique(np.concatenate([top, rng.choice(len(g), size=count - len(top), replace=False)]))
    fd = fd_grad(energy, batch, term, field, idx, h=h)
    scale = max(np.abs(g[idx]).max(), 1e-6)
    np.testing.assert_allclose(g[idx], fd, rtol=rtol, atol=atol * scale, err_msg=f"{term} wrt {field}")
