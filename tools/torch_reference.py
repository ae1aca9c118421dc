"""Plain-PyTorch reference of the grasp loss terms (correctness reference in tests, speed baseline in benchmarks).

Same definitions as adfg_warp.energy / kernels/*.py, written as dense batched tensor algebra: every grasp, point,
primitive and triangle is a tensor axis; Python loops only run over chunks (to bound memory), objects and fingers.
Gradients come from torch autograd. Transforms are [..., 7] tensors ``(p, q_xyzw)`` as in Warp.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from adfg_warp.kernels.enums import PrimType

# ---------------------------------------------------------------------------------------------- transforms


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate ``v [..., 3]`` by quaternions ``q [..., 4]`` (xyzw; same formula as Warp, valid for unit q)."""
    u, w = q[..., :3], q[..., 3:4]
    return v * (2.0 * w * w - 1.0) + torch.cross(u, v, dim=-1) * 2.0 * w + u * (2.0 * (u * v).sum(-1, keepdim=True))


def quat_conj(q: torch.Tensor) -> torch.Tensor:
    return torch.cat([-q[..., :3], q[..., 3:4]], dim=-1)


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    av, aw, bv, bw = a[..., :3], a[..., 3:4], b[..., :3], b[..., 3:4]
    v = aw * bv + bw * av + torch.cross(av, bv, dim=-1)
    w = aw * bw - (av * bv).sum(-1, keepdim=True)
    return torch.cat([v, w], dim=-1)


def transform_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """``a * b`` for [..., 7] transforms."""
    return torch.cat([quat_rotate(a[..., 3:], b[..., :3]) + a[..., :3], quat_mul(a[..., 3:], b[..., 3:])], dim=-1)


def transform_point_inv(X: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
    """``inverse(X) * p`` (Warp's ``transform_inverse`` then ``transform_point``)."""
    qi = quat_conj(X[..., 3:])
    return quat_rotate(qi, p) - quat_rotate(qi, X[..., :3])


# ---------------------------------------------------------------------------------------------- mesh SDF


def closest_point_on_triangles(p: torch.Tensor, a: torch.Tensor, b: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
    """Closest points ``[n, T, 3]`` of points ``p [n, 3]`` on triangles ``a, b, c [T, 3]``.

    The closest point is the plane projection when it falls inside the triangle, else the closest point on one of
    the three edges; degenerate triangles fall back to their edges.
    """
    p = p[:, None, :]
    a, b, c = a[None], b[None], c[None]

    def seg(x0, x1):
        e = x1 - x0
        t = ((p - x0) * e).sum(-1, keepdim=True) / (e * e).sum(-1, keepdim=True).clamp_min(1e-30)
        return x0 + t.clamp(0.0, 1.0) * e

    n = torch.cross(b - a, c - a, dim=-1)
    nn = (n * n).sum(-1, keepdim=True)
    proj = p - ((p - a) * n).sum(-1, keepdim=True) / nn.clamp_min(1e-30) * n
    # barycentric inside test via sub-triangle orientation
    s0 = (torch.cross(b - a, proj - a, dim=-1) * n).sum(-1)
    s1 = (torch.cross(c - b, proj - b, dim=-1) * n).sum(-1)
    s2 = (torch.cross(a - c, proj - c, dim=-1) * n).sum(-1)
    inside = (s0 >= 0) & (s1 >= 0) & (s2 >= 0) & (nn[..., 0] > 1e-30)
    cands = torch.stack([seg(a, b), seg(b, c), seg(c, a)], dim=0)  # [3, n, T, 3]
    d = ((cands - p[None]) ** 2).sum(-1)
    best = d.argmin(0)
    edge = torch.gather(cands, 0, best[None, ..., None].expand(1, *best.shape, 3))[0]
    return torch.where(inside[..., None], proj, edge)


def winding_number(p: torch.Tensor, a: torch.Tensor, b: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
    """Generalized winding number ``[n]`` of points ``p [n, 3]`` (Van Oosterom–Strackee solid angles / 4π)."""
    A, B, C = a[None] - p[:, None], b[None] - p[:, None], c[None] - p[:, None]
    la, lb, lc = A.norm(dim=-1), B.norm(dim=-1), C.norm(dim=-1)
    det = (A * torch.cross(B, C, dim=-1)).sum(-1)
    den = la * lb * lc + (A * B).sum(-1) * lc + (A * C).sum(-1) * lb + (B * C).sum(-1) * la
    return (2.0 * torch.atan2(det, den)).sum(-1) / (4.0 * math.pi)


def mesh_sdf(points: torch.Tensor, vertices: torch.Tensor, faces: torch.Tensor, *, chunk: int = 256,
             with_sign: bool = True) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Exact SDF of ``points [N, 3]`` to a triangle mesh: (sdf [N], nearest face [N], closest point [N, 3]).

    Nearest triangle by brute force over all faces, ``chunk`` points at a time; sign from the winding number
    (> 0.5 inside → negative). The closest point is detached, so the gradient is ``(p − cp)/|p − cp| · sign``.
    """
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    out_d, out_f, out_cp = [], [], []
    for s in range(0, points.shape[0], chunk):
        p = points[s : s + chunk]
        with torch.no_grad():
            cp = closest_point_on_triangles(p.detach(), a, b, c)
            d2 = ((cp - p.detach()[:, None]) ** 2).sum(-1)
            face = d2.argmin(1)
            best = cp[torch.arange(len(p)), face]
            sign = torch.ones(len(p), dtype=p.dtype, device=p.device)
            if with_sign:
                sign = torch.where(winding_number(p.detach(), a, b, c) > 0.5, -1.0, 1.0).to(p.dtype)
        dist = ((p - best) ** 2).sum(-1).clamp_min(0.0)
        dist = torch.where(dist > 0, dist, torch.ones_like(dist)).sqrt() * (dist > 0)
        out_d.append(sign * dist)
        out_f.append(face)
        out_cp.append(best)
    return torch.cat(out_d), torch.cat(out_f), torch.cat(out_cp)


def face_normals(vertices: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    n = torch.cross(b - a, c - a, dim=-1)
    return n / n.norm(dim=-1, keepdim=True).clamp_min(1e-30)


# ---------------------------------------------------------------------------------------------- grid SDF


def grid_sdf(values: torch.Tensor, origin: torch.Tensor, cell: torch.Tensor, grasp_object: torch.Tensor,
             points: torch.Tensor) -> torch.Tensor:
    """Trilinear grid SDF ``[B, P]``; ``values [O, res, res, res]``, ``origin [O, 3]``, ``cell [O]``.

    Outside the grid box: sample at the clamped point plus the distance to the box (as kernels/sdf.py).
    """
    res = values.shape[1]
    org = origin[grasp_object][:, None, :]
    h = cell[grasp_object][:, None, None]
    hi = org + h * (res - 1)
    pc = torch.minimum(torch.maximum(points, org), hi)
    e2 = ((points - pc) ** 2).sum(-1)
    outside = torch.where(e2 > 0, e2, torch.ones_like(e2)).sqrt() * (e2 > 0)
    g = (pc - org) / h
    i0 = g.detach().floor().long().clamp(0, res - 2)
    f = g - i0.to(g.dtype)
    vol = values[grasp_object]  # [B, res, res, res]
    bidx = torch.arange(points.shape[0], device=points.device)[:, None]
    out = 0.0
    for dx in (0, 1):
        wx = f[..., 0] if dx else 1.0 - f[..., 0]
        for dy in (0, 1):
            wy = f[..., 1] if dy else 1.0 - f[..., 1]
            for dz in (0, 1):
                wz = f[..., 2] if dz else 1.0 - f[..., 2]
                v = vol[bidx, i0[..., 0] + dx, i0[..., 1] + dy, i0[..., 2] + dz]
                out = out + wx * wy * wz * v
    return out + outside


# ---------------------------------------------------------------------------------------------- primitives


def prim_sdf(prim_type: torch.Tensor, size: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
    """SDF ``[..., C]`` of points ``p [..., C, 3]`` in each primitive's frame; ``prim_type [C]``, ``size [C, 3]``."""
    r = size[:, 0]
    sphere = p.norm(dim=-1) - r
    z = torch.maximum(torch.minimum(p[..., 2], size[:, 1]), -size[:, 1])
    q = p.clone()
    q = torch.stack([p[..., 0], p[..., 1], p[..., 2] - z], dim=-1)
    capsule = q.norm(dim=-1) - r
    bq = p.abs() - size
    box = bq.clamp_min(0.0).norm(dim=-1) + bq.max(dim=-1).values.clamp_max(0.0)
    return torch.where(prim_type == PrimType.SPHERE, sphere, torch.where(prim_type == PrimType.CAPSULE, capsule, box))


def prim_world(link_X_world: torch.Tensor, prim_link: torch.Tensor, prim_X_link: torch.Tensor) -> torch.Tensor:
    """World transforms ``[B, C, 7]`` of the primitives."""
    return transform_mul(link_X_world[:, prim_link], prim_X_link[None].expand(link_X_world.shape[0], -1, -1))


def prim_sdf_at(points: torch.Tensor, link_X_world, prim_link, prim_type, prim_X_link, prim_size) -> torch.Tensor:
    """SDF ``[B, N, C]`` of every primitive at world points ``[B, N, 3]``."""
    X = prim_world(link_X_world, prim_link, prim_X_link)[:, None]  # [B, 1, C, 7]
    local = transform_point_inv(X, points[:, :, None, :])
    return prim_sdf(prim_type, prim_size, local)


# ---------------------------------------------------------------------------------------------- the terms


@dataclass
class TorchObjects:
    """Torch copies of what the reference needs from an ObjectModel (host data; equal point counts per object)."""

    vertices: list[torch.Tensor]
    faces: list[torch.Tensor]
    points: torch.Tensor  # [O, N, 3]
    func_sets: list[torch.Tensor]
    grasp_sets: list[torch.Tensor]
    com: torch.Tensor  # [O, 3]
    sdf_values: torch.Tensor  # [O, res, res, res]
    sdf_origin: torch.Tensor
    sdf_cell: torch.Tensor

    @classmethod
    def from_model(cls, model, dtype=torch.float32) -> TorchObjects:
        t = lambda a: torch.as_tensor(np.asarray(a), dtype=dtype)  # noqa: E731
        off = model.host["point_offsets"]
        pts = model.points.numpy()
        O, res = model.object_count, model.sdf_res
        sizes = np.diff(off)
        if np.any(sizes != sizes[0]):
            raise ValueError("TorchObjects: every object needs the same surface point count")
        fo, go = model.host["func_offsets"], model.host["grasp_offsets"]
        fp, gp = model.func_points.numpy(), model.grasp_points.numpy()
        return cls(
            vertices=[t(m.points.numpy()) for m in model.meshes],
            faces=[torch.as_tensor(m.indices.numpy().reshape(-1, 3).astype(np.int64)) for m in model.meshes],
            points=t(pts).reshape(O, -1, 3),
            func_sets=[t(fp[fo[o] : fo[o + 1]]) for o in range(O)],
            grasp_sets=[t(gp[go[o] : go[o + 1]]) for o in range(O)],
            com=t(model.com.numpy()),
            sdf_values=t(model.sdf_values.numpy()).reshape(O, res, res, res),
            sdf_origin=t(model.sdf_origin.numpy()),
            sdf_cell=t(model.sdf_cell.numpy()),
        )


def chamfer(anchors: torch.Tensor, sets: list[torch.Tensor], grasp_object: torch.Tensor):
    """Squared symmetric Chamfer ``[B]`` and mean nearest distances (hand→object, object→hand) ``[B]``.

    ``anchors [B, A, 3]``; object sets padded to a common length and masked, then one ``torch.cdist``.
    """
    m_max = max(len(s) for s in sets)
    pad = torch.zeros(len(sets), m_max, 3, dtype=anchors.dtype)
    mask = torch.zeros(len(sets), m_max, dtype=torch.bool)
    for o, s in enumerate(sets):
        pad[o, : len(s)] = s
        mask[o, : len(s)] = True
    y, valid = pad[grasp_object], mask[grasp_object]  # [B, M, 3], [B, M]
    d2 = torch.cdist(anchors, y, compute_mode="donot_use_mm_for_euclid_dist") ** 2  # [B, A, M]
    big = torch.finfo(anchors.dtype).max
    h2o = d2.masked_fill(~valid[:, None, :], big).min(dim=2).values  # [B, A]
    o2h = d2.min(dim=1).values  # [B, M]
    count = valid.sum(1).to(anchors.dtype)
    sqrt = lambda x: torch.where(x > 0, x, torch.ones_like(x)).sqrt() * (x > 0)  # noqa: E731
    cd = h2o.mean(1) + (o2h * valid).sum(1) / count
    d_h2o = sqrt(h2o).mean(1)
    d_o2h = (sqrt(o2h) * valid).sum(1) / count
    return cd, d_h2o, d_o2h


def force_closure(contacts: torch.Tensor, objects: TorchObjects, grasp_object: torch.Tensor, *, eps: float = 1e-6):
    """``(L_FC [B], mean contact distance [B])``; ``c_i = −s (x − cp)/‖x − cp‖`` (inward, constant, see wrench.py)."""
    B, K, _ = contacts.shape
    normals = torch.zeros_like(contacts)
    dist = torch.zeros(B, K, dtype=contacts.dtype)
    for o in torch.unique(grasp_object).tolist():
        sel = torch.nonzero(grasp_object == o)[:, 0]
        p = contacts[sel].reshape(-1, 3)
        d, face, cp = mesh_sdf(p, objects.vertices[o], objects.faces[o])
        with torch.no_grad():
            e = p - cp
            n = -torch.sign(d)[:, None] * e / e.norm(dim=-1, keepdim=True).clamp_min(1e-30)
            flat = e.norm(dim=-1) <= 1e-6
            n[flat] = -face_normals(objects.vertices[o], objects.faces[o])[face[flat]]
        normals = normals.index_put((sel,), n.reshape(len(sel), K, 3))
        dist = dist.index_put((sel,), d.abs().reshape(len(sel), K))
    r = contacts - objects.com[grasp_object][:, None, :]
    f = normals.sum(1)
    t = torch.cross(r, normals, dim=-1).sum(1)
    fc = ((f * f).sum(-1) + (t * t).sum(-1) + eps * eps).sqrt()
    return fc, dist.mean(1)


def hand_part_penetration(objects: TorchObjects, grasp_object, link_X_world, prim_link, prim_type, prim_X_link,
                          prim_size, *, chunk: int = 32):
    """L_IP ``[B]`` = Σ over object points and primitives of ``relu(−SDF_prim)``, dense, ``chunk`` grasps at a time."""
    out = []
    for s in range(0, grasp_object.shape[0], chunk):
        g = grasp_object[s : s + chunk]
        sdf = prim_sdf_at(objects.points[g], link_X_world[s : s + chunk], prim_link, prim_type, prim_X_link, prim_size)
        out.append(torch.relu(-sdf).sum((1, 2)))
    return torch.cat(out)


def sp_mask(prim_link: torch.Tensor, prim_pair: torch.Tensor, surface_link: torch.Tensor) -> torch.Tensor:
    """``[P, C]`` mask: surface point p counts against primitive c (c paired with a primitive of p's link)."""
    C = prim_link.shape[0]
    allowed = torch.zeros(C, int(max(prim_link.max(), surface_link.max())) + 1, dtype=torch.bool)
    for i, j in prim_pair.tolist():
        if prim_link[i] != prim_link[j]:
            allowed[i, prim_link[j]] = True
            allowed[j, prim_link[i]] = True
    return allowed[:, surface_link].T.contiguous()


def self_penetration(surface_points, surface_link, link_X_world, prim_link, prim_type, prim_X_link, prim_size,
                     prim_pair):
    """``(L_SP [B], d_SP [B])`` from all primitive SDFs at all surface points, masked by :func:`sp_mask`."""
    sdf = prim_sdf_at(surface_points, link_X_world, prim_link, prim_type, prim_X_link, prim_size)  # [B, P, C]
    depth = torch.relu(-sdf) * sp_mask(prim_link, prim_pair, surface_link)[None].to(sdf.dtype)
    return depth.sum((1, 2)), depth.amax((1, 2))


def object_penetration(objects: TorchObjects, grasp_object, surface_points):
    """Σ relu(−grid SDF) over hand surface points ``[B]``."""
    return torch.relu(-grid_sdf(objects.sdf_values, objects.sdf_origin, objects.sdf_cell, grasp_object,
                                surface_points)).sum(1)


def exact_penetration_depth(objects: TorchObjects, grasp_object, points) -> torch.Tensor:
    """d_IP ``[B]``: max depth of points inside the mesh (exact SDF, winding-number sign)."""
    out = torch.zeros(points.shape[0], dtype=points.dtype)
    for o in torch.unique(grasp_object).tolist():
        sel = torch.nonzero(grasp_object == o)[:, 0]
        d, _, _ = mesh_sdf(points[sel].reshape(-1, 3), objects.vertices[o], objects.faces[o])
        out[sel] = torch.relu(-d).reshape(len(sel), -1).amax(1)
    return out


def energy_terms(objects: TorchObjects, hand: dict, batch: dict, *, eps: float = 1e-6) -> dict[str, torch.Tensor]:
    """Unweighted per-grasp terms ``{name: [B]}`` with the names of ``adfg_warp.energy.TERM_NAMES``.

    ``hand``: prim_link, prim_type, prim_X_link, prim_size, prim_pair, surface_link, anchor_func_offsets (tensors).
    ``batch``: grasp_object, surface_points, link_X_world, anchor_func, anchor_grasp, contact_points, grasp_finger.
    """
    g = batch["grasp_object"]
    off = hand["anchor_func_offsets"].tolist()
    per_finger = torch.stack([chamfer(batch["anchor_func"][:, off[f] : off[f + 1]], objects.func_sets, g)[0]
                              for f in range(len(off) - 1)], dim=1)
    func = per_finger.gather(1, batch["grasp_finger"][:, None].long())[:, 0]
    grasp = chamfer(batch["anchor_grasp"], objects.grasp_sets, g)[0]
    fc, contact = force_closure(batch["contact_points"], objects, g, eps=eps)
    prim = (hand["prim_link"], hand["prim_type"], hand["prim_X_link"], hand["prim_size"])
    ip = hand_part_penetration(objects, g, batch["link_X_world"], *prim)
    pen = object_penetration(objects, g, batch["surface_points"])
    sp, _ = self_penetration(batch["surface_points"], hand["surface_link"], batch["link_X_world"], *prim,
                             hand["prim_pair"])
    return {"func": func, "grasp": grasp, "fc": fc, "contact": contact, "ip": ip, "pen": pen, "sp": sp,
            "func_per_finger": per_finger}
