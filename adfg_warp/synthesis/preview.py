"""Pictures of grasps: object mesh coloured by part label, hand collision primitives as solid surfaces (PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import DatasetError
from adfg_warp.hands.spec import spec_from_attrs
from adfg_warp.kernels.enums import PrimType
from adfg_warp.objects.asset import PartLabel
from adfg_warp.rotations import quat_to_matrix

_LABEL_COLOURS = {PartLabel.OTHER: (0.75, 0.75, 0.75), PartLabel.GRASP: (0.35, 0.55, 0.85),
                  PartLabel.FUNCTIONAL: (0.95, 0.35, 0.2)}
"""OTHER grey, GRASP blue, FUNCTIONAL red-orange."""


def _primitive_surface(kind: PrimType, size: np.ndarray, n: int = 10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid surface (X, Y, Z) [n, n] of a primitive in its own frame (capsule along z)."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n))
    x, y, z = np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)
    if kind == PrimType.SPHERE:
        r = size[0]
        return r * x, r * y, r * z
    if kind == PrimType.CAPSULE:  # a sphere stretched along z by the half height
        r, h = size[0], size[1]
        return r * x, r * y, r * z + np.sign(z) * h
    # PrimType.BOX: a cube map of the unit sphere, scaled
    m = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(z))
    return size[0] * x / m, size[1] * y / m, size[2] * z / m


def draw_grasp(ax, vertices, faces, face_labels, hand_model, link_pos, link_rot, title: str = "") -> None:
    """Draw one grasp on a matplotlib 3-D axis: labelled object mesh + hand primitives at the given link poses."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    tris = vertices[faces]
    colours = np.array([_LABEL_COLOURS.get(int(lab), (0.5, 0.5, 0.5)) for lab in face_labels])
    ax.add_collection3d(Poly3DCollection(tris, facecolors=colours, edgecolors="none", alpha=0.55))
    host = hand_model.host
    for link, kind, xform, size in zip(host["prim_link"], host["prim_type"], host["prim_X_link"], host["prim_size"]):
        x, y, z = _primitive_surface(PrimType(int(kind)), size)
        local = np.stack([x, y, z], axis=-1) @ quat_to_matrix(xform[3:]).T + xform[:3]
        world = local @ link_rot[link].T + link_pos[link]
        ax.plot_surface(world[..., 0], world[..., 1], world[..., 2], color=(0.93, 0.78, 0.6), linewidth=0,
                        antialiased=False, shade=True, alpha=0.9)
    pts = np.concatenate([vertices, link_pos], axis=0)
    centre, half = (pts.max(0) + pts.min(0)) / 2, (pts.max(0) - pts.min(0)).max() / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_axis_off()
    ax.set_title(title, fontsize=8)


def render_preview(path: str | Path, out: str | Path, *, count: int = 6, device: str = "cpu",
                   include_rejected: bool = False) -> str:
    """Render up to ``count`` grasps of a dataset (accepted ones first) to ``out`` (PNG); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import warp as wp

    from adfg_warp.hands.fk import HandFK, link_q_to_numpy
    from adfg_warp.hands.model import HandModel

    store = GraspStore.open(path)
    attrs = store.attrs()
    g = store.read_grasps(["q", "object_index", "scale_factor", "accepted", "d_g", "d_f", "d_ip", "d_sp"])
    if len(g["accepted"]) == 0:
        raise DatasetError(f"{path}: no grasps to render (the dataset is empty)")
    order = np.flatnonzero(g["accepted"]) if not include_rejected else np.argsort(~g["accepted"], kind="stable")
    if len(order) == 0:
        order = np.arange(len(g["accepted"]))  # nothing accepted: show what there is, titles say so
    # Round-robin over objects, so a picture of a multi-category dataset shows every category before repeating one.
    groups = [order[g["object_index"][order] == o] for o in np.unique(g["object_index"][order])]
    order = np.array([grp[k] for k in range(max(len(x) for x in groups)) for grp in groups if k < len(grp)])
    order = order[:count]
    spec = spec_from_attrs(attrs, path)
    hand = HandModel.from_spec(spec, device)
    fk = HandFK(hand, len(order), requires_grad=False)
    fk.forward(wp.array(g["q"][order], dtype=float, device=device))
    pos, rot = link_q_to_numpy(fk.link_q)
    objects = store.read_objects()
    # Two panels per grasp: looking down the object's thinnest canonical axis (z: the side silhouette of a drill,
    # stapler or bottle) and an oblique view.
    views = ((90, -90), (25, -55))
    per_row = 2 if len(order) > 1 else 1
    cols = per_row * len(views)
    rows = int(np.ceil(len(order) / per_row))
    fig = plt.figure(figsize=(3.6 * cols, 3.9 * rows), dpi=100)
    for i, row in enumerate(order):
        obj = int(g["object_index"][row])
        vertices, faces, labels = store.object_mesh(obj)
        vertices = vertices * float(g["scale_factor"][row])
        status = "accepted" if g["accepted"][row] else "rejected"
        title = (f"{objects['name'][obj]} ({status})\nd_G {g['d_g'][row] * 1000:.1f} mm  d_F {g['d_f'][row] * 1000:.1f}"
                 f" mm  d_IP {g['d_ip'][row] * 1000:.1f} mm  d_SP {g['d_sp'][row] * 1000:.1f} mm")
        for k, (elev, azim) in enumerate(views):
            ax = fig.add_subplot(rows, cols, i * len(views) + k + 1, projection="3d")
            draw_grasp(ax, vertices, faces, labels, hand, pos[i], rot[i], title if k == 0 else "")
            ax.view_init(elev=elev, azim=azim)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return str(out)
