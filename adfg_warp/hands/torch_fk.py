"""Torch forward kinematics of a hand spec (autograd), matching the Warp FK; for the CVAE decoder and references.

Built straight from the ``HandModel`` host arrays (same link order, joint tables and point sets as the Warp path), so
no URDF round trip is needed and mimic joints work::

    tfk = TorchHandFK(model)                       # or TorchHandFK.from_spec(spec)
    pos, rot = tfk(q)                              # q [B, 9 + dof] → [B, L, 3], [B, L, 3, 3]
    points, normals = tfk.points("surface", pos, rot)

Two arithmetics of the same FK. The default walks the links one by one (a Rodrigues matrix and two products per
link, ~20 operators each): the synthesis and validation references are bit-exact with it. ``batched=True`` (the
CVAE's training and inference) computes every joint's local transform in one batched Rodrigues (mimic couplings as
one gather, scale and offset) and composes the links level by level of the kinematic tree, all links of one depth
in one 4×4 product: a few operators per tree level instead of per link (fewer launches on a GPU), values equal to
rounding (tests/hands/test_torch_fk.py).
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from adfg_warp.errors import KernelInputError
from adfg_warp.hands import layout
from adfg_warp.hands.model import POINT_SETS, HandModel, JointType, build_host_arrays
from adfg_warp.hands.spec import HandSpec
from adfg_warp.rotations import quat_to_matrix


def axis_angle_matrix(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Rodrigues rotation: unit ``axis [3]`` and ``angle [B]`` [rad] → ``[B, 3, 3]``."""
    x, y, z = axis
    zero = torch.zeros((), dtype=axis.dtype, device=axis.device)
    k = torch.stack([torch.stack([zero, -z, y]), torch.stack([z, zero, -x]), torch.stack([-y, x, zero])])
    eye = torch.eye(3, dtype=axis.dtype, device=axis.device)
    s, c = torch.sin(angle)[:, None, None], torch.cos(angle)[:, None, None]
    return eye + s * k + (1 - c) * (k @ k)


def skew(axis: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[..., 3, 3]`` of vectors ``[..., 3]``."""
    x, y, z = np.moveaxis(axis, -1, 0)
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)


def tree_levels(parent: list[int]) -> list[np.ndarray]:
    """Links of each depth of the kinematic tree (root alone at depth 0), ascending; parents come first."""
    depth = [0] * len(parent)
    for link in range(1, len(parent)):
        if not 0 <= parent[link] < link:
            raise KernelInputError(f"link_parent[{link}] = {parent[link]}: a link's parent must come before it")
        depth[link] = depth[parent[link]] + 1
    return [np.flatnonzero(np.asarray(depth) == d) for d in range(max(depth) + 1)]


def point_map(link: np.ndarray, local: np.ndarray, link_count: int, *, affine: bool = True) -> np.ndarray:
    """Linear map from link frames to the world coordinates of a point set: ``[L · 3 · 4, P · 3]`` (``affine``; rows
    ``(l, i, j)`` of the frames ``[R | t]``, so ``points = frames.reshape(B, -1) @ map``) or ``[L · 3 · 3, P · 3]``
    (rotations only, for normals). A point's column holds its local coordinates (and 1) at its link's rows, zeros
    elsewhere: one dense product for all points, its backward a product too (no scatter). The zeros add exact
    zeros, so each coordinate is the same 3 (4) products; a non-finite frame would spread to every point."""
    P = len(link)
    coords = np.concatenate([local, np.ones((P, 1))], 1) if affine else np.asarray(local, np.float64)
    out = np.zeros((link_count, 3, coords.shape[1], P, 3))
    for i in range(3):
        out[link, i, :, np.arange(P), i] = coords
    return out.reshape(link_count * 3 * coords.shape[1], P * 3)


class TorchHandFK(torch.nn.Module):
    """Differentiable torch FK; buffers follow ``.to(device/dtype)``. ``batched``: level-by-level arithmetic (see
    the module docstring; its extra tables are non-persistent buffers, so a state dict is the same either way)."""

    def __init__(self, model: HandModel | dict, *, dtype: torch.dtype = torch.float32, device: str = "cpu",
                 batched: bool = False):
        super().__init__()
        host = model.host if isinstance(model, HandModel) else model
        self.link_count = int(host["link_parent"].shape[0])
        self.dof_count = int(host["joint_lower"].shape[0])
        self.link_parent = [int(v) for v in host["link_parent"]]
        self.link_type = [int(v) for v in host["link_joint_type"]]
        self.link_dof = [int(v) for v in host["link_dof"]]
        X = host["link_X_parent"].astype(np.float64)
        def as_t(a):
            return torch.as_tensor(np.asarray(a, dtype=np.float64), dtype=dtype, device=device)
        self.register_buffer("joint_pos", as_t(X[:, :3]))
        self.register_buffer("joint_rot", as_t(quat_to_matrix(X[:, 3:], normalize=False)))
        self.register_buffer("joint_axis", as_t(host["link_joint_axis"]))
        self.register_buffer("mimic_scale", as_t(host["link_mimic_scale"]))
        self.register_buffer("mimic_offset", as_t(host["link_mimic_offset"]))
        self.point_names = []
        for name in POINT_SETS:
            if f"{name}_link" not in host:
                continue
            self.point_names.append(name)
            self.register_buffer(f"{name}_link", torch.as_tensor(host[f"{name}_link"].astype(np.int64), device=device))
            self.register_buffer(f"{name}_local", as_t(host[f"{name}_local"]))
            if f"{name}_normal" in host:
                self.register_buffer(f"{name}_normal", as_t(host[f"{name}_normal"]))
        self.batched = bool(batched)
        if self.batched:
            self._init_levels(X, host, as_t, device)
            for name in self.point_names:
                link = host[f"{name}_link"].astype(np.int64)
                self.register_buffer(f"{name}_map", as_t(point_map(link, host[f"{name}_local"], self.link_count)),
                                     persistent=False)
                if f"{name}_normal" in host:
                    self.register_buffer(f"{name}_normal_map",
                                         as_t(point_map(link, host[f"{name}_normal"], self.link_count, affine=False)),
                                         persistent=False)

    def _init_levels(self, X: np.ndarray, host: dict, as_t, device: str) -> None:
        """Tables of the batched arithmetic. Links in level order (depth by depth); per non-root link its local
        transform ``X_parent · J(θ)`` is ``X4 + sin θ · X4 K + (1 − cos θ) · X4 K² + θ · X4 A`` (K: the joint axis'
        cross-product matrix of a revolute joint, A: the axis as a translation of a prismatic one, zero otherwise;
        θ = scale · angle[dof] + offset, 0 for a fixed joint), so the three products with X4 are constants."""
        levels = tree_levels(self.link_parent)
        order = np.concatenate(levels)
        moving = order[1:]
        kind = np.asarray(self.link_type)[moving]
        revolute, prismatic = kind == JointType.REVOLUTE, kind == JointType.PRISMATIC
        x4 = np.zeros((len(moving), 4, 4))
        x4[:, :3, :3] = quat_to_matrix(X[moving, 3:], normalize=False)
        x4[:, :3, 3] = X[moving, :3]
        x4[:, 3, 3] = 1.0
        axis = np.asarray(host["link_joint_axis"], np.float64)[moving]
        k = np.zeros((len(moving), 4, 4))
        k[:, :3, :3] = skew(axis) * revolute[:, None, None]
        a = np.zeros((len(moving), 4, 4))
        a[:, :3, 3] = axis * prismatic[:, None]
        basis = np.stack([x4 @ k, x4 @ k @ k, x4 @ a], 1).reshape(len(moving), 3, 16)  # [M, 3, 16]
        fixed = ~(revolute | prismatic)
        dof = np.where(fixed, self.dof_count, np.asarray(self.link_dof)[moving])  # fixed: the zero column
        self.register_buffer("level_x", as_t(x4.reshape(len(moving), 16)), persistent=False)
        self.register_buffer("level_basis", as_t(basis), persistent=False)
        self.register_buffer("level_scale", as_t(np.where(fixed, 0.0, host["link_mimic_scale"][moving])),
                             persistent=False)
        self.register_buffer("level_offset", as_t(np.where(fixed, 0.0, host["link_mimic_offset"][moving])),
                             persistent=False)
        self.register_buffer("level_dof", torch.as_tensor(dof.astype(np.int64), device=device), persistent=False)
        position = np.argsort(order)  # a link's place in level order
        self.register_buffer("level_link", torch.as_tensor(position, device=device), persistent=False)
        self.register_buffer("level_bottom", as_t([[[0.0, 0.0, 0.0, 1.0]]]), persistent=False)
        self.level_sizes = [len(lv) for lv in levels[1:]]
        starts = [int(position[lv[0]]) for lv in levels]
        for d, lv in enumerate(levels[1:], 1):  # a level's parents, as indices into the previous level
            parents = position[np.asarray(self.link_parent)[lv]] - starts[d - 1]
            self.register_buffer(f"level_parent_{d}", torch.as_tensor(parents.astype(np.int64), device=device),
                                 persistent=False)

    @classmethod
    def from_spec(cls, spec: HandSpec, *, point_density: float | None = None, point_count: int | None = None,
                  seed: int = 0, dtype: torch.dtype = torch.float32, device: str = "cpu",
                  batched: bool = False) -> TorchHandFK:
        """Build from a spec; surface sampling identical to ``HandModel.from_spec`` with the same arguments."""
        return cls(build_host_arrays(spec, point_density=point_density, point_count=point_count, seed=seed),
                   dtype=dtype, device=device, batched=batched)

    def forward(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``q [B, 9 + dof]`` → link positions ``[B, L, 3]`` [m] and rotations ``[B, L, 3, 3]`` in the q frame."""
        if q.ndim != 2 or q.shape[1] != layout.q_width(self.dof_count):
            raise KernelInputError(f"q: expected shape [B, {layout.q_width(self.dof_count)}], got {tuple(q.shape)}")
        if self.batched:
            return self._forward_levels(q)
        angles = layout.joints(q)
        pos = [layout.translation(q)]
        rot = [layout.rot6d_to_matrix(layout.rotation6d(q))]
        for link in range(1, self.link_count):
            parent = self.link_parent[link]
            p = pos[parent] + (rot[parent] @ self.joint_pos[link][:, None])[..., 0]
            r = rot[parent] @ self.joint_rot[link]
            kind, dof = self.link_type[link], self.link_dof[link]
            if kind != JointType.FIXED:
                angle = self.mimic_scale[link] * angles[:, dof] + self.mimic_offset[link]
                if kind == JointType.REVOLUTE:
                    r = r @ axis_angle_matrix(self.joint_axis[link], angle)
                else:
                    p = p + (r @ self.joint_axis[link][:, None])[..., 0] * angle[:, None]
            pos.append(p)
            rot.append(r)
        return torch.stack(pos, 1), torch.stack(rot, 1)

    def _forward_levels(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The batched arithmetic of :meth:`forward` (tables: :meth:`_init_levels`); transforms ``[links, B, 4, 4]``
        while composing, so a level's links are one contiguous block."""
        B = q.shape[0]
        theta = torch.addcmul(self.level_offset, F.pad(layout.joints(q), (0, 1))[:, self.level_dof], self.level_scale)
        coef = torch.stack([torch.sin(theta), 1.0 - torch.cos(theta), theta], dim=0)  # [3, B, M]
        local = self.level_x[:, None] + torch.einsum("kbm,mkn->mbn", coef, self.level_basis)
        local = local.view(self.level_x.shape[0], B, 4, 4)  # [M, B, 4, 4], non-root links in level order
        root = torch.cat([layout.rot6d_to_matrix(layout.rotation6d(q)), layout.translation(q)[:, :, None]], dim=2)
        level = torch.cat([root, self.level_bottom.expand(B, 1, 4)], dim=1)[None]  # [1, B, 4, 4]
        levels = [level]
        for d, block in enumerate(local.split(self.level_sizes), 1):  # split: one backward op, not one per level
            level = level[getattr(self, f"level_parent_{d}")] @ block
            levels.append(level)
        T = torch.cat(levels, 0).transpose(0, 1)[:, self.level_link]  # [B, L, 4, 4], link order
        return T[..., :3, 3], T[..., :3, :3]

    def points(self, name: str, pos: torch.Tensor, rot: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """World points ``[B, P, 3]`` and rotated normals (``None`` where the set has none) of a point set."""
        if name not in self.point_names:
            raise KernelInputError(f"unknown point set {name!r}; known: {', '.join(self.point_names)}")
        if self.batched:
            B = pos.shape[0]
            frames = torch.cat([rot, pos[..., None]], dim=-1).reshape(B, -1)  # [B, L · 3 · 4]
            world = getattr(self, f"{name}_map")
            P = world.shape[1] // 3
            points = (frames @ world).view(B, P, 3)
            normal_map = getattr(self, f"{name}_normal_map", None)
            normals = None if normal_map is None else (rot.reshape(B, -1) @ normal_map).view(B, P, 3)
            return points, normals
        link = getattr(self, f"{name}_link")
        local = getattr(self, f"{name}_local")
        r = rot[:, link]
        points = pos[:, link] + (r @ local[None, :, :, None])[..., 0]
        normal = getattr(self, f"{name}_normal", None)
        normals = None if normal is None else (r @ normal[None, :, :, None])[..., 0]
        return points, normals
