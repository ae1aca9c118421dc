"""Torch forward kinematics of a hand spec (autograd), matching the Warp FK; for the CVAE decoder and references.

Built straight from the ``HandModel`` host arrays (same link order, joint tables and point sets as the Warp path), so
no URDF round trip is needed and mimic joints work::

    tfk = TorchHandFK(model)                       # or TorchHandFK.from_spec(spec)
    pos, rot = tfk(q)                              # q [B, 9 + dof] → [B, L, 3], [B, L, 3, 3]
    points, normals = tfk.points("surface", pos, rot)
"""

from __future__ import annotations

import numpy as np
import torch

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


class TorchHandFK(torch.nn.Module):
    """Differentiable torch FK; buffers follow ``.to(device/dtype)``."""

    def __init__(self, model: HandModel | dict, *, dtype: torch.dtype = torch.float32, device: str = "cpu"):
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

    @classmethod
    def from_spec(cls, spec: HandSpec, *, point_density: float | None = None, point_count: int | None = None,
                  seed: int = 0, dtype: torch.dtype = torch.float32, device: str = "cpu") -> TorchHandFK:
        """Build from a spec; surface sampling identical to ``HandModel.from_spec`` with the same arguments."""
        return cls(build_host_arrays(spec, point_density=point_density, point_count=point_count, seed=seed),
                   dtype=dtype, device=device)

    def forward(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``q [B, 9 + dof]`` → link positions ``[B, L, 3]`` [m] and rotations ``[B, L, 3, 3]`` in the q frame."""
        if q.ndim != 2 or q.shape[1] != layout.q_width(self.dof_count):
            raise KernelInputError(f"q: expected shape [B, {layout.q_width(self.dof_count)}], got {tuple(q.shape)}")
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

    def points(self, name: str, pos: torch.Tensor, rot: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """World points ``[B, P, 3]`` and rotated normals (``None`` where the set has none) of a point set."""
        if name not in self.point_names:
            raise KernelInputError(f"unknown point set {name!r}; known: {', '.join(self.point_names)}")
        link = getattr(self, f"{name}_link")
        local = getattr(self, f"{name}_local")
        r = rot[:, link]
        points = pos[:, link] + (r @ local[None, :, :, None])[..., 0]
        normal = getattr(self, f"{name}_normal", None)
        normals = None if normal is None else (r @ normal[None, :, :, None])[..., 0]
        return points, normals
