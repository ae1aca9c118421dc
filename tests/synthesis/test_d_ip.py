"""d_IP from the hand's collision primitives (adfg_warp/energy/penetration.py, kernels/penetration.py): values
against analytic depths and a NumPy dense-sampling reference, the 0.5 mm corner the surface samples miss, determinism.
No gradient test: d_IP is a filter metric, never differentiated."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import warp as wp
from adfg_warp.kernels.enums import PrimType
from scipy.spatial.transform import Rotation

from adfg_warp.energy import HandGeometry, exact_penetration_depth
from adfg_warp.energy.penetration import D_IP_TOLERANCE, primitive_penetration_depth
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.model import ObjectModel

HALF = np.array([0.06, 0.04, 0.02])
"""Half extents [m] of the box object (its SDF is analytic, so the mesh's exact SDF is known everywhere)."""
TYPES = [PrimType.SPHERE, PrimType.CAPSULE, PrimType.BOX]
SIZES = np.array([[0.01, 0.0, 0.0], [0.008, 0.015, 0.0], [0.012, 0.007, 0.004]])
FAR = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0])


def box_objects(device: str, half=HALF) -> ObjectModel:
    m = trimesh.creation.box(extents=2.0 * np.asarray(half)).subdivide().subdivide()
    v, f = np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)
    asset = ObjectAsset("box", "test", v, f, np.full(len(f), int(PartLabel.GRASP), np.int8))
    return ObjectModel.build([asset], device, point_count=64, sdf_res=24, seed=0, cell_res=8)


def toy_hand(device: str) -> HandGeometry:
    """Three links, one primitive each (sphere, capsule, box), primitive frame = link frame."""
    return HandGeometry.from_arrays(
        link_count=3, prim_link=[0, 1, 2], prim_type=TYPES, prim_X_link=np.tile([0, 0, 0, 0, 0, 0, 1.0], (3, 1)),
        prim_size=SIZES, prim_pair=np.zeros((0, 2)), surface_link=[0, 1, 2], anchor_func_offsets=[0, 1],
        anchor_grasp_count=0, contact_count=0, device=device)


def depth(objects, hand, links: np.ndarray, device: str, grasp_object=None) -> np.ndarray:
    links = np.asarray(links, np.float32).reshape(-1, hand.link_count, 7)
    g = np.zeros(len(links), np.int32) if grasp_object is None else np.asarray(grasp_object, np.int32)
    return primitive_penetration_depth(objects, hand, wp.array(g, dtype=wp.int32, device=device),
                                       wp.array(links, dtype=wp.transform, device=device))


# ---------------------------------------------------------------------------------------- NumPy reference
def box_sdf(x: np.ndarray, half=HALF) -> np.ndarray:
    q = np.abs(x) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def sphere_points(r: float, n: int) -> np.ndarray:
    """Fibonacci points on a sphere of radius r."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    t = np.pi * (1.0 + 5 ** 0.5) * i
    s = np.sqrt(1.0 - z * z)
    return r * np.stack([s * np.cos(t), s * np.sin(t), z], axis=1)


def surface_points(kind: PrimType, size: np.ndarray, spacing: float) -> np.ndarray:
    """Dense samples of a primitive's surface (primitive frame), about ``spacing`` apart."""
    r = size[0]
    if kind == PrimType.SPHERE:
        return sphere_points(r, int(4 * np.pi * r * r / spacing ** 2))
    if kind == PrimType.CAPSULE:
        h = size[1]
        t, z = np.meshgrid(np.linspace(0, 2 * np.pi, int(2 * np.pi * r / spacing)),
                           np.linspace(-h, h, int(2 * h / spacing)))
        cyl = np.stack([r * np.cos(t).ravel(), r * np.sin(t).ravel(), z.ravel()], axis=1)
        ball = sphere_points(r, int(4 * np.pi * r * r / spacing ** 2))
        caps = np.concatenate([ball[ball[:, 2] >= 0] + [0, 0, h], ball[ball[:, 2] < 0] - [0, 0, h]])
        return np.concatenate([cyl, caps])
    out = []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        u, v = np.meshgrid(np.linspace(-size[b], size[b], int(2 * size[b] / spacing) + 1),
                           np.linspace(-size[c], size[c], int(2 * size[c] / spacing) + 1))
        for s in (-1.0, 1.0):
            p = np.zeros((u.size, 3))
            p[:, a], p[:, b], p[:, c] = s * size[a], u.ravel(), v.ravel()
            out.append(p)
    return np.concatenate(out)


def reference_depth(links: np.ndarray, spacing: float) -> float:
    """Max depth inside the box object of dense samples of every toy primitive at ``links [3, 7]``."""
    best = 0.0
    for k, kind in enumerate(TYPES):
        p = surface_points(kind, SIZES[k], spacing)
        x = Rotation.from_quat(links[k, 3:]).apply(p) + links[k, :3]
        best = max(best, float(np.max(-box_sdf(x))))
    return best


# ------------------------------------------------------------------------------------------------- tests
def test_analytic_depths(device):
    """Flat contacts with the top face (z = HALF[2]): the deepest surface point is known exactly."""
    objects, hand = box_objects(device), toy_hand(device)
    top = HALF[2]
    s = np.sin(np.pi / 4)
    tilt = Rotation.from_euler("x", 37, degrees=True)
    corners = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) * SIZES[2]
    low = tilt.apply(corners)[:, 2].min()
    cases = [  # (links, expected depth)
        ([[0.01, 0.0, top + 0.01 - 0.0005, 0, 0, 0, 1], FAR, FAR], 0.0005),        # sphere
        ([FAR, [0.0, 0.0, top + 0.008 - 0.0007, 0, s, 0, s], FAR], 0.0007),       # capsule lying along x
        ([FAR, [0.0, 0.0, top + 0.015 + 0.008 - 0.0012, 0, 0, 0, 1], FAR], 0.0012),  # capsule upright (cap)
        ([FAR, FAR, [0.0, 0.0, top - 0.0004 - low, *tilt.as_quat()]], 0.0004),  # box edge down
        ([[0.0, 0.0, top + 0.0105, 0, 0, 0, 1], FAR, FAR], 0.0),                   # 0.5 mm clear
    ]
    links = np.array([c[0] for c in cases], np.float64)
    got = depth(objects, hand, links, device)
    want = np.array([c[1] for c in cases])
    assert np.all(got <= want + 2e-6), (got, want)
    assert np.all(got >= want - D_IP_TOLERANCE - 2e-6), (got, want)


def test_matches_dense_numpy_sampling(device):
    """Random poses about the box's faces, edges and corners: within the stated bound of a dense NumPy sampling."""
    objects, hand = box_objects(device), toy_hand(device)
    rng = np.random.default_rng(4)
    B = 6
    links = np.zeros((B, 3, 7))
    sign = rng.choice([-1.0, 1.0], size=(B, 3, 3))
    links[:, :, :3] = sign * (HALF + rng.uniform(-0.004, 0.012, size=(B, 3, 3)))  # about corners and edges
    links[:, :, 3:] = Rotation.random(B * 3, random_state=5).as_quat().reshape(B, 3, 4)
    got = depth(objects, hand, links, device)
    spacing = 2e-4  # the samples' max distance to any surface point is below ~0.15 mm
    ref = np.array([reference_depth(links[b], spacing) for b in range(B)])
    assert np.count_nonzero(ref > 1e-3) >= 3  # the poses do penetrate
    assert np.all(got >= ref - D_IP_TOLERANCE - 2e-6), (got, ref)
    assert np.all(got <= ref + 1.5e-4), (got, ref)


def test_catches_the_corner_that_surface_samples_miss():
    """Shadow's palm box with one corner 0.5 mm inside a slab: the surface samples (the former d_IP) miss it."""
    device = "cpu"
    spec = load_hand_spec("shadow")
    model = HandModel.from_spec(spec, device)
    hand = HandGeometry.from_hand_model(model, device)
    types, sizes, links = model.prim_type.numpy(), model.prim_size.numpy(), model.prim_link.numpy()
    c = int(np.argmax(np.where(types == PrimType.BOX, np.prod(sizes, axis=1), -1.0)))  # the largest box
    X = model.prim_X_link.numpy()[c].astype(np.float64)
    slab_half = np.array([0.3, 0.3, 0.02])
    objects = box_objects(device, slab_half)
    # a link rotation that points one box corner straight down (−z)
    corner = sizes[c].astype(np.float64)
    R_prim = Rotation.align_vectors([[0.0, 0.0, -1.0]], [corner])[0]
    R_link = R_prim * Rotation.from_quat(X[3:]).inv()
    low_world = R_prim.apply(corner) + R_link.apply(X[:3])  # corner position relative to the link origin
    pose = np.tile(FAR, (model.link_count, 1)) * np.r_[10.0 * np.ones(3), np.ones(4)]
    L = int(links[c])
    pose[L, :3] = np.array([0.0, 0.0, slab_half[2] - 0.0005]) - low_world
    pose[L, 3:] = R_link.as_quat()
    # every primitive of the other links is far away; those on link L besides c must not touch the slab
    others = [k for k in range(len(links)) if links[k] == L and k != c]
    for k in others:
        centre = R_link.apply(model.prim_X_link.numpy()[k, :3]) + pose[L, :3]
        assert centre[2] > slab_half[2] + 0.03
    new = depth(objects, hand, pose[None], device)[0]
    # the former d_IP: the hand's surface samples on that link
    surf_link, surf_local = model.surface_link.numpy(), model.surface_local.numpy().astype(np.float64)
    pts = np.full((len(surf_link), 3), 10.0)
    on = surf_link == L
    pts[on] = R_link.apply(surf_local[on]) + pose[L, :3]
    old = exact_penetration_depth(objects, wp.zeros(1, dtype=wp.int32, device=device),
                                  wp.array(pts[None].astype(np.float32), dtype=wp.vec3, device=device))[0]
    assert old < 0.25e-3, old
    assert 0.5e-3 - D_IP_TOLERANCE - 2e-6 <= new <= 0.5e-3 + 2e-6, new


def test_deterministic_and_batch_independent(device):
    objects, hand = box_objects(device), toy_hand(device)
    rng = np.random.default_rng(9)
    B = 16
    links = np.zeros((B, 3, 7))
    links[:, :, :3] = rng.uniform(-1.0, 1.0, size=(B, 3, 3)) * (HALF + 0.008)
    links[:, :, 3:] = Rotation.random(B * 3, random_state=2).as_quat().reshape(B, 3, 4)
    a = depth(objects, hand, links, device)
    b = depth(objects, hand, links, device)
    assert a.tobytes() == b.tobytes()
    perm = rng.permutation(B)
    c = depth(objects, hand, links[perm], device)
    assert c.tobytes() == a[perm].tobytes()
    assert np.count_nonzero(a > 0) >= 4


def test_bad_tolerance_is_refused():
    from adfg_warp.errors import KernelInputError

    objects, hand = box_objects("cpu"), toy_hand("cpu")
    with pytest.raises(KernelInputError, match="tolerance"):
        primitive_penetration_depth(objects, hand, wp.zeros(1, dtype=wp.int32), wp.zeros((1, 3), dtype=wp.transform),
                                    tolerance=0.0)
