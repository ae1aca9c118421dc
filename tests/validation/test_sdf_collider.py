"""The ``sdf`` collider's contacts (kernels/sdf_contacts.py) against analytic signed distances: sphere, capsule and
box primitives against a plane (a slab's top face), a sphere, a box and a concave slot; Newton's contact conventions;
the per-primitive reduction; the culling grid's bound; determinism across batch layouts; too small buffers refused."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from adfg_warp.kernels import sdf_contacts as kern

from adfg_warp.errors import ConfigError, SimulationError
from adfg_warp.validation.config import SixAxisConfig
from adfg_warp.validation.sdf_collider import SdfCollider, primitive_samples

newton = pytest.importorskip("newton")
wp = pytest.importorskip("warp")

ROWS = 64  # contact rows per world: more than any case here needs
GAP = 0.002  # per shape: contacts up to 4 mm of separation (Newton adds both shapes' gaps)


def _quat_matrix(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _axis_quat(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([np.sin(angle / 2) * axis, [np.cos(angle / 2)]])


def _box_sdf(p, half, center=(0.0, 0.0, 0.0)):
    """Exact SDF of an axis-aligned box and its gradient (outward normal), p [N, 3]."""
    q = np.abs(p - center) - half
    out = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    inside = np.minimum(q.max(axis=1), 0.0)
    d = out + inside
    eps = 1e-6
    grad = np.stack([(_box_sdf_value(p + e, half, center) - _box_sdf_value(p - e, half, center)) / (2 * eps)
                     for e in np.eye(3) * eps], axis=1)
    return d, grad / np.linalg.norm(grad, axis=1, keepdims=True)


def _box_sdf_value(p, half, center):
    q = np.abs(p - center) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


SLAB_HALF = np.array([0.1, 0.1, 0.01])
SLAB_CENTER = np.array([0.0, 0.0, -0.01])  # top face = the plane z = 0
SPHERE_R = 0.03
CUBE_HALF = np.array([0.02, 0.025, 0.015])
# Notched block (as tests/usd): 6 x 4 x 4 cm with a 2 cm wide, 3 cm deep slot from the top; the solid is the union
# of a floor and two walls, so outside it (in the slot) the distance is the least of the three box distances.
NOTCH_PARTS = [(np.array([0.03, 0.02, 0.0125]), np.array([0.0, 0.0, -0.0075])),
               (np.array([0.01, 0.02, 0.0075]), np.array([-0.02, 0.0, 0.0125])),
               (np.array([0.01, 0.02, 0.0075]), np.array([0.02, 0.0, 0.0125]))]


def _notch_mesh():
    block = trimesh.creation.box(extents=(0.06, 0.04, 0.04))
    slot = trimesh.creation.box(extents=(0.02, 0.06, 0.03))
    slot.apply_translation((0.0, 0.0, 0.02))
    return block.difference(slot)


def _notch_sdf(p):
    """Distance and outward normal; exact outside the solid. ``ok`` marks the samples the reference decides: outside
    the solid and not equidistant from two of its parts (there the closest point is not unique)."""
    parts = [_box_sdf(p, h, c) for h, c in NOTCH_PARTS]
    d = np.stack([d for d, _ in parts], axis=1)
    pick = np.argmin(d, axis=1)
    grad = np.stack([g for _, g in parts], axis=1)[np.arange(len(p)), pick]
    two = np.sort(d, axis=1)[:, :2]
    return d.min(axis=1), grad, (two[:, 0] > 1e-5) & (two[:, 1] - two[:, 0] > 1e-4)


def _all(f):
    def sdf(p):
        d, n = f(p)
        return d, n, np.ones(len(p), dtype=bool)
    return sdf


OBJECTS = {
    "plane": (lambda: trimesh.creation.box(extents=2 * SLAB_HALF).apply_translation(SLAB_CENTER),
              _all(lambda p: _box_sdf(p, SLAB_HALF, SLAB_CENTER)), 1e-6, 2e-6),
    "sphere": (lambda: trimesh.creation.icosphere(subdivisions=5, radius=SPHERE_R),
               _all(lambda p: (np.linalg.norm(p, axis=1) - SPHERE_R, p / np.linalg.norm(p, axis=1, keepdims=True))),
               # facets of a 5-times subdivided icosphere lie at most r (1 - cos(edge angle)) inside the sphere
               # and the closest facet point may sit that far aside of the radial one
               3e-5, 2e-4),
    "box": (lambda: trimesh.creation.box(extents=2 * CUBE_HALF), _all(lambda p: _box_sdf(p, CUBE_HALF)), 1e-6, 2e-6),
    "slot": (_notch_mesh, _notch_sdf, 1e-6, 2e-6),
}


def _model(prim: str, obj: str, worlds: int):
    mesh = OBJECTS[obj][0]()
    t = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    t.default_shape_cfg.gap = GAP
    hand = t.add_body()
    if prim == "sphere":
        t.add_shape_sphere(hand, radius=0.008)
    elif prim == "capsule":
        t.add_shape_capsule(hand, radius=0.007, half_height=0.012)
    else:
        t.add_shape_box(hand, hx=0.01, hy=0.006, hz=0.004)
    body = t.add_body()
    t.add_shape_mesh(body, mesh=newton.Mesh(np.asarray(mesh.vertices, np.float32),
                                            np.asarray(mesh.faces, np.int32).ravel()))
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, 0.0))
    builder.replicate(t, worlds)
    return builder.finalize("cpu")


def _run(prim, obj, poses, rows=None, object_poses=None):
    """Collide ``poses [W, 7]`` of the hand primitive (object at ``object_poses`` or the origin); returns the
    collider, contacts as host arrays and the world-frame sample points [W, n, 3] with their radii."""
    W = len(poses)
    model = _model(prim, obj, W)
    col = SdfCollider(SixAxisConfig(nconmax=rows or ROWS), model, W)
    state = model.state()
    bq = state.body_q.numpy()
    bq[0::2] = poses
    bq[1::2] = object_poses if object_poses is not None else [0, 0, 0, 0, 0, 0, 1]
    state.body_q.assign(bq)
    col.collide(state)
    c = col.contacts
    out = {k: getattr(c, f"rigid_contact_{k}").numpy() for k in
           ("shape0", "shape1", "point0", "point1", "normal", "offset0", "offset1", "margin0", "margin1")}
    out["count"] = int(c.rigid_contact_count.numpy()[0])
    pts, rad = primitive_samples(int(model.shape_type.numpy()[0]), model.shape_scale.numpy()[0])
    world = np.stack([pose[:3] + pts @ _quat_matrix(pose[3:]).T for pose in poses])
    return col, out, world, rad, pts


def _poses(prim, obj):
    """Hand primitive poses per case: touching, penetrating, tilted and out of reach."""
    tilt = _axis_quat([1, 1, 0], 0.6)
    flat = [0, 0, 0, 1]
    side = _axis_quat([0, 1, 0], np.pi / 2)  # a capsule's axis (z) along x
    if obj == "plane":
        return np.array([[0.0, 0.0, 0.0095, *flat], [0.01, -0.02, 0.005, *tilt], [0.0, 0.0, 0.006, *side],
                         [0.0, 0.0, 0.03, *flat]])
    if obj == "sphere":
        return np.array([[0.0, 0.0, 0.0395, *flat], [0.021, 0.021, 0.012, *tilt], [0.0, 0.036, 0.0, *side],
                         [0.0, 0.0, 0.06, *flat]])
    if obj == "box":  # over a face, an edge and a corner; and far away
        return np.array([[0.0, 0.0, 0.022, *flat], [0.027, 0.0, 0.021, *tilt], [0.026, 0.03, 0.02, *side],
                         [0.0, 0.0, 0.05, *flat]])
    # slot: down in the slot near its floor, against a wall (inside the block's convex hull), above the slot
    return np.array([[0.0025, 0.0, 0.0135, *flat], [0.001, 0.005, 0.018, *tilt], [-0.0015, 0.0, 0.012, *side],
                     [0.0, 0.0, 0.045, *flat]])


@pytest.mark.parametrize("obj", ["plane", "sphere", "box", "slot"])
@pytest.mark.parametrize("prim", ["sphere", "capsule", "box"])
def test_contacts_match_analytic_sdf(prim, obj):
    poses = _poses(prim, obj)
    col, c, world_pts, rad, local = _run(prim, obj, poses)
    sdf, tol, point_tol = OBJECTS[obj][1:]
    rows = col.rows_per_world
    assert c["count"] == rows * len(poses)
    assert not col.dropped().any()
    checked = 0
    for w, pose in enumerate(poses):
        d, n_out, ok = sdf(world_pts[w])
        sep = d - rad
        R = _quat_matrix(pose[3:])
        block = slice(w * rows, (w + 1) * rows)
        live = c["shape0"][block] >= 0
        # Rows are active samples, each once, in sample order (ambiguous ones: at the reach limit); at most the rows,
        # holding the deepest active sample and the extremes of the active ones along the eight diagonals.
        expect = sep <= 2 * GAP
        clear = np.abs(sep - 2 * GAP) > 10 * tol + 1e-6
        got_pts = c["point0"][block][live] @ R.T + pose[:3]
        got_idx = [int(np.argmin(np.linalg.norm(world_pts[w] - p, axis=1))) for p in got_pts]
        np.testing.assert_array_equal(np.unique(got_idx), got_idx)
        assert np.all(expect[got_idx] | ~clear[got_idx]) and len(got_idx) <= col.rows_per_shape
        sure = expect & clear
        assert sure.any() == live.any() or not sure.any()
        if sure.any():
            assert np.min(sep[got_idx]) <= np.min(sep[sure]) + tol + 1e-6
            for diag in np.array(np.meshgrid([1, -1], [1, -1], [1, -1])).reshape(3, -1).T:
                score = local @ diag
                assert np.max(score[got_idx]) >= np.max(score[sure]) - 1e-6
        assert w != 3 or not live.any(), "out-of-reach pose made contacts"
        if not live.any():
            continue
        assert np.all(c["shape0"][block][live] == 2 * w) and np.all(c["shape1"][block][live] == 2 * w + 1)
        keep = ok[got_idx]  # rows whose closest point the reference decides
        i = np.array(got_idx)[keep]
        live = np.flatnonzero(live)[keep]
        checked += len(i)
        n = c["normal"][block][live]
        np.testing.assert_allclose(n, -n_out[i], atol=max(20 * tol / 0.003, 1e-4))
        np.testing.assert_allclose(c["margin0"][block][live], rad[i], atol=1e-7)
        np.testing.assert_allclose(c["margin1"][block][live], 0.0, atol=0)
        # Newton's separation: dot(n, p1 - p0) - margin0 - margin1 (object at the origin, identity)
        p1 = c["point1"][block][live]
        got_sep = np.einsum("ij,ij->i", n, p1 - got_pts[keep]) - c["margin0"][block][live]
        np.testing.assert_allclose(got_sep, sep[i], atol=tol + 2e-6)
        # The object point is the closest surface point: sample point minus the signed distance along the normal.
        np.testing.assert_allclose(p1, world_pts[w][i] - d[i, None] * n_out[i], atol=point_tol)
        np.testing.assert_allclose(c["offset0"][block][live], (c["margin0"][block][live][:, None] * n) @ R, atol=1e-6)
    assert checked >= 3, "the poses must make contacts that the reference decides"


def test_concave_slot_is_not_hulled():
    """A ball down in the slot, 1.5 cm inside the block's convex hull, touches only the slot floor."""
    poses = np.array([[0.0, 0.0, 0.0135, 0, 0, 0, 1]])
    _, c, _, _, _ = _run("sphere", "slot", poses)
    live = c["shape0"] >= 0
    assert live.sum() == 1
    np.testing.assert_allclose(c["normal"][live], [[0.0, 0.0, -1.0]], atol=1e-6)
    np.testing.assert_allclose(c["point1"][live], [[0.0, 0.0, 0.005]], atol=1e-6)


def test_moved_object_frames():
    """Object and primitive both moved and rotated: contacts equal the unmoved case mapped by the same motion."""
    poses = _poses("capsule", "box")[:3]
    _, ref, _, _, _ = _run("capsule", "box", poses)
    q = _axis_quat([0.3, -1.0, 0.5], 1.1)
    R = _quat_matrix(q)
    t = np.array([0.1, -0.2, 0.05])
    moved = np.array([np.concatenate([t + R @ p[:3], _qmul(q, p[3:])]) for p in poses])
    _, got, _, _, _ = _run("capsule", "box", moved, object_poses=np.tile(np.concatenate([t, q]), (3, 1)))
    np.testing.assert_array_equal(got["shape0"], ref["shape0"])
    live = ref["shape0"] >= 0
    np.testing.assert_allclose(got["normal"][live], ref["normal"][live] @ R.T, atol=2e-5)
    for key in ("point0", "point1", "offset0", "offset1", "margin0"):
        np.testing.assert_allclose(got[key][live], ref[key][live], atol=2e-5)


def _qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def test_same_world_alone_and_in_a_batch_is_bit_identical():
    poses = _poses("box", "slot")
    col, batch, _, _, _ = _run("box", "slot", poses)
    rows = col.rows_per_world
    for w in range(len(poses)):
        _, alone, _, _, _ = _run("box", "slot", poses[w:w + 1])
        for key in ("shape0", "point0", "point1", "normal", "offset0", "offset1", "margin0"):
            got = batch[key][w * rows:(w + 1) * rows]
            ref = alone[key][:rows]
            if key == "shape0":
                ref = np.where(ref >= 0, ref + 2 * w, ref)
            np.testing.assert_array_equal(got, ref, err_msg=key)


def test_repeat_collide_is_deterministic():
    poses = _poses("box", "sphere")
    col, c1, _, _, _ = _run("box", "sphere", poses)
    model = col.model
    state = model.state()
    bq = state.body_q.numpy()
    bq[0::2] = poses
    state.body_q.assign(bq)
    for _ in range(2):
        col.collide(state)
    np.testing.assert_array_equal(col.contacts.rigid_contact_normal.numpy(), c1["normal"])
    np.testing.assert_array_equal(col.contacts.rigid_contact_point1.numpy(), c1["point1"])


def test_box_flat_on_a_plane_keeps_its_corners():
    """A box pressed 0.5 mm into the plane activates its whole bottom face (15 samples): the reduction keeps the four
    bottom corners, within the 16 rows of the shape."""
    poses = np.array([[0.0, 0.0, 0.0035, 0, 0, 0, 1]])
    col, c, world_pts, _, _ = _run("box", "plane", poses, rows=16)  # nconmax 16: 16 rows for the one shape
    live = c["shape0"] >= 0
    assert col.rows_per_world == 16 and 4 <= live.sum() <= 16
    assert col.load()["active_samples"] > 16 and not col.dropped().any()  # so the reduction runs
    got = np.round(c["point0"][live], 6)
    for corner in np.array(np.meshgrid([-0.01, 0.01], [-0.006, 0.006], [-0.004])).reshape(3, -1).T:
        assert np.isclose(got, corner, atol=1e-6).all(axis=1).any(), corner
    # float32: the closest point on a 20 cm triangle is rounded to ~1e-8 m, over a 0.5 mm distance
    np.testing.assert_allclose(c["normal"][live], np.tile([0.0, 0.0, -1.0], (live.sum(), 1)), atol=1e-4)


def test_too_few_solver_contacts_is_a_config_error():
    with pytest.raises(ConfigError, match="nconmax = 8.*nconmax >= 10"):
        _run("box", "plane", np.array([[0.0, 0.0, 0.0035, 0, 0, 0, 1]]), rows=8)
    with pytest.raises(SimulationError, match="rows_per_shape = 9 must exceed 9"):
        SdfCollider(SixAxisConfig(), _model("box", "plane", 1), 1, rows_per_shape=9)


def test_primitive_samples():
    pts, r = primitive_samples(int(newton.GeoType.CAPSULE), (0.01, 0.02, 0.0), segment_spacing=0.005)
    np.testing.assert_allclose(pts[:, 2], np.linspace(-0.02, 0.02, 9))
    assert len(primitive_samples(int(newton.GeoType.CAPSULE), (0.01, 0.02, 0.0), segment_spacing=0.001)[0]) == 41
    assert np.all(r == 0.01)
    pts, r = primitive_samples(int(newton.GeoType.BOX), (0.01, 0.005, 0.0025), spacing=0.005)
    half = np.array([0.01, 0.005, 0.0025])
    assert np.all(r == 0) and len(np.unique(pts, axis=0)) == len(pts)
    assert np.all(np.isclose(np.abs(pts), half).any(axis=1)), "every sample is on a face"
    corners = np.array(np.meshgrid(*[[-h, h] for h in half], indexing="ij")).reshape(3, -1).T
    assert all(np.isclose(pts, c).all(axis=1).any() for c in corners)
    gaps = [np.diff(np.unique(pts[:, a])).max() for a in range(3)]
    assert max(gaps) <= 0.005 + 1e-12
    with pytest.raises(SimulationError, match="not supported"):
        primitive_samples(int(newton.GeoType.CYLINDER), (0.01, 0.02, 0.0))


@wp.kernel(enable_backward=False)
def _cull_bound_kernel(
    # Model:
    values: wp.array(dtype=float),
    res: int,
    origin: wp.vec3,
    cell: float,
    # Data in:
    points_in: wp.array(dtype=wp.vec3),
    # Data out:
    lower_out: wp.array(dtype=float),
):
    i = wp.tid()
    lower_out[i] = kern.grid_cull_distance(values, 0, res, origin, cell, points_in[i])


@pytest.mark.parametrize("obj", ["box", "sphere", "slot"])
def test_grid_cull_is_a_lower_bound_of_the_exact_distance(obj):
    """The coarse grid only culls: its bound never exceeds the exact signed distance, so no contact within reach is
    culled; inside the grid box the bound is within 2·cell·√3 of it (the trilinear error plus the subtracted
    margin)."""
    col, _, _, _, _ = _run("sphere", obj, np.array([[0.0, 0.0, 0.2, 0, 0, 0, 1]]))
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.05, 0.05, size=(4000, 3))
    sdf, _, exact = OBJECTS[obj][1](pts)
    exact |= sdf > 0  # the slot reference is exact outside the solid
    pts, sdf = pts[exact], sdf[exact]
    near = np.abs(sdf) < 0.02
    lower = wp.zeros(len(pts), dtype=float)
    cell = float(col.grid_cell.numpy()[0])
    wp.launch(_cull_bound_kernel, dim=len(pts),
              inputs=[col.grid_values, col.grid_res, wp.vec3(*col.grid_origin.numpy()[0]), cell,
                      wp.array(pts.astype(np.float32), dtype=wp.vec3)], outputs=[lower])
    lower = lower.numpy()
    slack = 1e-6 + (3e-5 if obj == "sphere" else 0.0)  # float32; icosphere facets lie inside the sphere
    assert np.all(lower <= sdf + slack)
    lo = col.grid_origin.numpy()[0]
    inside = np.all((pts >= lo) & (pts <= lo + cell * (col.grid_res - 1)), axis=1)  # outside: the box distance
    assert (near & inside).sum() > 300
    assert np.all((sdf - lower)[near & inside] <= 2 * np.sqrt(3) * cell + slack)


def test_batch_size_caps_only_the_mesh_collider():
    from adfg_warp.validation.config import DETERMINISTIC_TRIANGLE_PAIRS, SixAxisConfig

    cfg = SixAxisConfig(worlds_per_batch=4096, deterministic=True)
    cap = DETERMINISTIC_TRIANGLE_PAIRS // cfg.triangle_pairs_per_world
    assert cfg.batch_size("cpu") == cap < 4096
    assert SixAxisConfig(worlds_per_batch=4096, deterministic=True, collider="sdf").batch_size("cpu") == 4096
    assert SixAxisConfig(worlds_per_batch=4096, deterministic=False).batch_size("cpu") == 4096


def _rest_depth(stiffness: float) -> float:
    """How deep [m] an 8 mm ball resting on the slab under gravity sinks with the sdf collider's contacts at
    ``stiffness`` (MuJoCo's soft contacts: the depth that carries the weight falls with the stiffness)."""
    t = newton.ModelBuilder(gravity=(0.0, 0.0, -9.81))
    newton.solvers.SolverMuJoCo.register_custom_attributes(t)
    t.default_shape_cfg.gap = GAP
    ball = t.add_body(xform=wp.transform((0.0, 0.0, 0.0085), wp.quat_identity()))
    t.add_shape_sphere(ball, radius=0.008)
    slab = t.add_link()
    mesh = OBJECTS["plane"][0]()
    t.add_shape_mesh(slab, mesh=newton.Mesh(np.asarray(mesh.vertices, np.float32),
                                            np.asarray(mesh.faces, np.int32).ravel()))
    t.add_articulation([t.add_joint_fixed(-1, slab)])
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, -9.81))
    builder.replicate(t, 1)
    model = builder.finalize("cpu")
    solver = newton.solvers.SolverMuJoCo(model, use_mujoco_contacts=False, njmax=100, nconmax=ROWS)
    col = SdfCollider(SixAxisConfig(nconmax=ROWS), model, 1, solver=solver, stiffness=stiffness)
    s0, s1, control = model.state(), model.state(), model.control()
    for _ in range(300):
        col.collide(s0)
        solver.step(s0, s1, control, col.contacts, 0.002)
        s0, s1 = s1, s0
    return 0.008 - float(s0.body_q.numpy()[ball, 2])


def test_stiffness_scales_the_rest_depth():
    """``stiffness`` divides the MuJoCo contact time constant by its square root: the ball's rest depth falls about
    as 1 / stiffness (not exactly: the impedance grows with depth), as with that many rows at the same point."""
    d1, d4 = _rest_depth(1.0), _rest_depth(4.0)
    assert 0.0 < d1 < 0.002 and 0.2 < d4 / d1 < 0.35, (d1, d4)
    with pytest.raises(SimulationError, match="stiffness = 0.0 must be positive"):
        _rest_depth(0.0)
