"""A self-contained HTML viewer of selected grasps: plain WebGL written here, no network, one file any browser opens.

The page shows one grasp at a time (next / previous buttons, arrow keys, or a click in the side list): the object
mesh with its part colours (grey / blue / red, as the preview PNG), decimated by vertex clustering when it has more
than ``max_faces`` faces, and the hand's collision primitives, translucent, posed by our FK. Drag to orbit, wheel to
zoom. The side list gives each grasp's row, object, d_g / d_f / d_ip / d_sp and validation result (hover for all).
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from adfg_warp.hands.model import build_host_arrays
from adfg_warp.kernels.enums import PrimType
from adfg_warp.usd.grasp_stage import METRICS, PART_COLOURS, UNKNOWN_COLOUR, GraspSelection, load_selection

VIEW_HAND_COLOUR = (0.85, 0.6, 0.4, 0.55)
"""Hand RGBA in the page: darker and more opaque than the USD stage's, as it is blended over white."""

def decimate(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, max_faces: int) -> tuple:
    """Vertex-clustering decimation: merge vertices on a grid coarse enough to leave at most ``max_faces`` faces
    (degenerate and repeated faces dropped; a kept face keeps its label). Returns ``(vertices, faces, labels)``."""
    if len(faces) <= max_faces:
        return vertices, faces, labels
    lo, hi = vertices.min(0), vertices.max(0)
    res = 128
    while True:
        cell = (hi - lo).max() / res
        key = np.floor((vertices - lo) / cell).astype(np.int64)
        uniq, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        f = inverse[faces]
        ok = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
        f, lab = f[ok], labels[ok]
        _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
        first = np.sort(first)
        if len(first) <= max_faces or res <= 4:
            sums = np.zeros((len(uniq), 3))
            np.add.at(sums, inverse, vertices)
            centres = sums / np.bincount(inverse, minlength=len(uniq))[:, None]
            return centres, f[first], lab[first]
        res = int(res * 0.75)


def _primitive_mesh(kind: int, size: np.ndarray, n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Triangles ``[T, 3, 3]`` and vertex normals ``[T, 3, 3]`` of a primitive in its own frame (capsule along z)."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n + 1), np.linspace(0, np.pi, n + 1))
    x, y, z = np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)
    normal = np.stack([x, y, z], -1)
    if kind == PrimType.SPHERE:
        p = size[0] * normal
    elif kind == PrimType.CAPSULE:
        p = size[0] * normal + np.stack([0 * z, 0 * z, np.sign(z) * size[1]], -1)
    else:  # BOX: the unit sphere pushed onto the cube, scaled; normals along the dominant axis
        m = np.abs(normal).max(-1, keepdims=True)
        p = normal / m * size[:3]
        normal = np.where(np.abs(normal) == m, np.sign(normal), 0.0)
    quads = [(i, j) for i in range(n) for j in range(n)]
    tri_p, tri_n = [], []
    for i, j in quads:
        for a, b, c in (((i, j), (i + 1, j), (i + 1, j + 1)), ((i, j), (i + 1, j + 1), (i, j + 1))):
            tri_p.append([p[a], p[b], p[c]])
            tri_n.append([normal[a], normal[b], normal[c]])
    return np.array(tri_p), np.array(tri_n)


def _hand_payload(sel: GraspSelection) -> dict:
    """The hand's primitives as triangles in their link frames (positions, normals, link per triangle)."""
    from adfg_warp.rotations import quat_to_matrix

    host = build_host_arrays(sel.spec, point_count=1)
    pos, nrm, link = [], [], []
    xforms, sizes = np.asarray(host["prim_X_link"]).reshape(-1, 7), np.asarray(host["prim_size"]).reshape(-1, 3)
    for l, kind, xform, size in zip(host["prim_link"], host["prim_type"], xforms, sizes):
        tp, tn = _primitive_mesh(int(kind), np.asarray(size, np.float64))
        r = quat_to_matrix(np.asarray(xform[3:], np.float64))
        pos.append(tp @ r.T + xform[:3])
        nrm.append(tn @ r.T)
        link.append(np.full(len(tp), int(l)))
    return {"pos": np.round(np.concatenate(pos).reshape(-1), 5).tolist(),
            "nrm": np.round(np.concatenate(nrm).reshape(-1), 3).tolist(),
            "link": np.concatenate(link).tolist(), "colour": list(VIEW_HAND_COLOUR)}


def view_payload(sel: GraspSelection, *, max_faces: int = 6000) -> dict:
    """Everything the page draws, JSON-ready: objects (decimated meshes, face colours), the hand, grasps."""
    from adfg_warp.dataset.store import GraspStore

    store = GraspStore.open(sel.path)
    g = sel.grasps
    used = [int(o) for o in np.unique(g["object_index"])]
    objects = {}
    for o in used:
        v, f, lab = decimate(*store.object_mesh(o), max_faces)
        colours = [PART_COLOURS.get(int(x), UNKNOWN_COLOUR) for x in lab]
        objects[str(o)] = {"name": str(sel.objects["name"][o]), "vertices": np.round(v, 5).reshape(-1).tolist(),
                           "faces": np.asarray(f).reshape(-1).tolist(),
                           "colours": np.round(np.array(colours).reshape(-1), 3).tolist()}
    grasps = []
    for k, row in enumerate(sel.rows):
        metrics = {m: float(g[m][k]) for m in METRICS}
        grasps.append({"row": int(row), "object": str(int(g["object_index"][k])),
                       "scale": float(g["scale_factor"][k]), "accepted": bool(g["accepted"][k]),
                       "validated": bool(g["validated"][k]), "success": bool(g["valid_success"][k]),
                       "func_success": bool(g["valid_func_success"][k]),
                       "metrics": {m: (None if not np.isfinite(x) else round(x, 7)) for m, x in metrics.items()},
                       "link_pos": np.round(sel.link_pos[k], 6).reshape(-1).tolist(),
                       "link_quat": np.round(sel.link_quat[k], 6).reshape(-1).tolist()})
    return {"dataset": str(sel.path), "hand": sel.spec.name, "objects": objects, "hand_mesh": _hand_payload(sel),
            "grasps": grasps}


def write_html(sel: GraspSelection, target: str | Path, *, max_faces: int = 6000) -> dict:
    """Write the viewer page of ``sel`` to ``target``; returns a summary (path, grasp count, bytes)."""
    payload = json.dumps(view_payload(sel, max_faces=max_faces), separators=(",", ":"))
    from adfg_warp.usd.grasp_view_page import PAGE

    page = PAGE
    page = (page.replace("{{TITLE}}", html.escape(f"{sel.spec.name} grasps: {sel.path.name}"))
            .replace("{{COUNT}}", str(len(sel.rows)))
            .replace("{{DATA}}", payload.replace("</", "<\\/")))
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(page)
    return {"format": "html", "out": str(target), "files": 1, "grasps": int(len(sel.rows)),
            "bytes": target.stat().st_size}


def export_html(path: str | Path, out: str | Path, *, select: str | None = None) -> dict:
    """``dataset export --format html``: ``out`` if it ends in ``.html``, else ``out/grasps.html``."""
    out = Path(out)
    target = out if out.suffix == ".html" else out / "grasps.html"
    return write_html(load_selection(path, select), target)


def preview_html(path: str | Path, png: str | Path) -> str:
    """``synth --preview X.png``'s companion ``X.html``: the accepted grasps, or every row when none is accepted."""
    from adfg_warp.errors import DatasetError

    try:
        sel = load_selection(path, None)
    except DatasetError:
        sel = load_selection(path, "0:")
    return write_html(sel, Path(png).with_suffix(".html"))["out"]
