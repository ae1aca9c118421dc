"""ScaleADFG-Net: the CVAE (PointNet encoders, MLP decoder, differentiable hand FK) and its two loss terms.

::

    c = PointNet(object points ⊕ features)                         condition [B, W]
    μ, log σ² = Linear(c, PointNet'(hand points))                    posterior q(z | x, y)      (training only)
    z = μ + σ·ε  (training)   |   z ~ N(0, I)  (inference)
    t, r6, a = MLP(c, z)  →  q = [t·s, GS(r6), lower + (upper − lower)·sigmoid(a)]   (hands/layout.py order)
    hand points = TorchHandFK(q).points("surface")

No batch normalisation: a sample's output depends on that sample only, so DDP over any number of processes
computes the loss of the same global batch.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from adfg_warp.hands import layout
from adfg_warp.hands.model import build_host_arrays
from adfg_warp.hands.spec import HandSpec
from adfg_warp.hands.torch_fk import TorchHandFK

IDENTITY_6D = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
"""Added to the decoder's raw 6-D rotation: an untrained decoder starts near the identity, never degenerate."""


def mlp(widths: list[int], *, last_activation: bool) -> nn.Sequential:
    """Linear layers ``widths[0] → … → widths[-1]`` with ReLU between (and after the last when asked)."""
    layers: list[nn.Module] = []
    for i in range(len(widths) - 1):
        layers.append(nn.Linear(widths[i], widths[i + 1]))
        if i < len(widths) - 2 or last_activation:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class PointNet(nn.Module):
    """Shared per-point MLP (ReLU after every layer) and a max pool: ``[B, N, C]`` → ``[B, widths[-1]]``.

    The last ReLU is applied after the pool (``max ∘ relu = relu ∘ max``) and the pool keeps its argmax: the same
    values and gradients (ties aside) without a ``[B, N, W]`` activation in the backward pass."""

    def __init__(self, in_dim: int, widths: list[int]):
        super().__init__()
        self.point_mlp = mlp([in_dim, *widths], last_activation=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(self.point_mlp(x).max(dim=1).values)


NEAREST_CHUNK = 1 << 25
"""Distance-matrix elements per chunk of the nearest-neighbour search (128 MiB of float32)."""


@torch.no_grad()
def nearest(a: torch.Tensor, b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Nearest neighbours between point clouds ``a [B, P, 3]`` and ``b [B, Q, 3]``: for every ``a`` point the index of
    the nearest ``b`` point ``[B, P]``, and for every ``b`` point that of the nearest ``a`` point ``[B, Q]``.

    Ranked by ``|y|² − 2 x·y`` (the squared distance less the query's own ``|x|²``), one fused batched product per
    direction so each reduction runs along contiguous memory, in chunks of whole batch rows of at most
    :data:`NEAREST_CHUNK` elements."""
    rows = max(1, NEAREST_CHUNK // max(a.shape[1] * b.shape[1], 1))
    to_b, to_a = [], []
    for s in range(0, a.shape[0], rows):
        x, y = a[s:s + rows], b[s:s + rows]
        to_b.append(torch.baddbmm(y.square().sum(-1)[:, None, :], x, y.transpose(1, 2), alpha=-2.0).argmin(dim=2))
        to_a.append(torch.baddbmm(x.square().sum(-1)[:, None, :], y, x.transpose(1, 2), alpha=-2.0).argmin(dim=2))
    return torch.cat(to_b), torch.cat(to_a)


def chamfer(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Squared Chamfer distance [m²] per batch row of point clouds ``a [B, P, 3]`` and ``b [B, Q, 3]`` → ``[B]``:
    mean over ``a`` of the squared distance to the nearest ``b`` point, plus the same from ``b`` to ``a``.

    The neighbours are found without autograd (:func:`nearest`); only the matched pairs' squared distances are
    differentiated, which is the gradient of the min over the distance matrix (ties aside) at ``[B, P + Q, 3]``
    cost instead of ``[B, P, Q]`` in the backward pass."""
    to_b, to_a = nearest(a.detach(), b.detach())
    near_b = torch.gather(b, 1, to_b[..., None].expand(-1, -1, 3))
    near_a = torch.gather(a, 1, to_a[..., None].expand(-1, -1, 3))
    return (a - near_b).square().sum(-1).mean(dim=1) + (b - near_a).square().sum(-1).mean(dim=1)


def kld(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(μ, σ²) ‖ N(0, I)) per row ``[B]``."""
    return -0.5 * (1.0 + logvar - mu.square() - logvar.exp()).sum(dim=1)


class ScaleADFGNet(nn.Module):
    """The CVAE for one hand (see the module docstring). ``feature_dim``: width of the per-point object features."""

    def __init__(self, spec: HandSpec, model_cfg: dict, *, feature_dim: int, hand_points: int, seed: int = 0):
        super().__init__()
        host = build_host_arrays(spec, point_count=int(hand_points), seed=seed)
        self.fk = TorchHandFK(host, batched=True)  # level-by-level arithmetic: fewer operators (GPU launches)
        self.dof_count = self.fk.dof_count
        self.latent = int(model_cfg["latent"])
        self.translation_scale = float(model_cfg["translation_scale"])
        widths = [int(w) for w in model_cfg["point_widths"]]
        width = widths[-1]
        self.feature_dim = int(feature_dim)
        self.register_buffer("joint_lower", torch.as_tensor(np.asarray(host["joint_lower"], np.float32)))
        self.register_buffer("joint_upper", torch.as_tensor(np.asarray(host["joint_upper"], np.float32)))
        self.register_buffer("identity_6d", torch.tensor(IDENTITY_6D))
        self.object_encoder = PointNet(3 + self.feature_dim, widths)
        self.hand_encoder = PointNet(3, widths)
        self.posterior = nn.Linear(2 * width, 2 * self.latent)
        out = layout.q_width(self.dof_count)
        self.decoder = nn.Sequential(mlp([width + self.latent, *[int(w) for w in model_cfg["decoder_widths"]]],
                                         last_activation=True),
                                     nn.Linear(int(model_cfg["decoder_widths"][-1]), out))

    @torch.no_grad()
    def init_output_bias(self, q: torch.Tensor) -> None:
        """Set the decoder's output bias so that an untrained network predicts the mean of grasps ``q [G, 9+dof]``
        (mean translation, the rotation nearest the mean rotation matrix, mean joint angles): training starts in
        the data's rotation basin instead of the identity's (the Chamfer loss has flipped-hand local minima)."""
        t = layout.translation(q).double().mean(0)
        mean_rot = layout.rot6d_to_matrix(layout.rotation6d(q).double()).mean(0)
        u, _, vh = torch.linalg.svd(mean_rot)
        rot = u @ torch.diag(torch.tensor([1.0, 1.0, float(torch.det(u @ vh))], dtype=u.dtype)) @ vh
        lower, upper = self.joint_lower.double(), self.joint_upper.double()
        frac = ((layout.joints(q).double().mean(0) - lower) / (upper - lower).clamp_min(1e-9)).clamp(1e-3, 1 - 1e-3)
        r6 = torch.cat([rot[:, 0], rot[:, 1]]) - self.identity_6d.double()
        bias = torch.cat([t / self.translation_scale, r6, torch.log(frac / (1 - frac))])
        self.decoder[-1].bias.copy_(bias.to(self.decoder[-1].bias.dtype))

    # ------------------------------------------------------------------ pieces
    def object_input(self, points: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        return torch.cat([points, features], dim=-1) if self.feature_dim else points

    def condition(self, points: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        """Object condition ``c [B, W]`` of points ``[B, N, 3]`` [m] and features ``[B, N, D]``."""
        return self.object_encoder(self.object_input(points, features))

    def encode(self, c: torch.Tensor, points: torch.Tensor, features: torch.Tensor, hand: torch.Tensor
               ) -> tuple[torch.Tensor, torch.Tensor]:
        """Posterior ``(μ, log σ²)`` ``[B, N_z]`` each, from the condition, the object and hand points ``[B, P, 3]``."""
        stats = self.posterior(torch.cat([c, self.hand_encoder(hand)], dim=-1))
        return stats[:, :self.latent], stats[:, self.latent:]

    def decode(self, c: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """Grasp parameters ``q [B, 9 + dof]`` (hands/layout.py), joints inside the hand's limits."""
        raw = self.decoder(torch.cat([c, z], dim=-1))
        t = layout.translation(raw) * self.translation_scale
        rot = layout.rot6d_to_matrix(layout.rotation6d(raw) + self.identity_6d)
        joints = self.joint_lower + (self.joint_upper - self.joint_lower) * torch.sigmoid(layout.joints(raw))
        return layout.make_q(t, rot, joints)

    def hand_points(self, q: torch.Tensor) -> torch.Tensor:
        """Hand surface points ``[B, P, 3]`` [m] at ``q`` (differentiable FK)."""
        pos, rot = self.fk(q)
        return self.fk.points("surface", pos, rot)[0]

    # ------------------------------------------------------------------ training / inference
    def forward(self, points: torch.Tensor, features: torch.Tensor, q_true: torch.Tensor, eps: torch.Tensor,
                hand_true: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """Reconstruction of ground-truth grasps ``q_true`` with posterior noise ``eps [B, N_z]``; per-row loss
        terms ``chamfer`` [m²] and ``kld``, and ``q`` / ``hand`` (predicted) for optional extra terms.
        ``hand_true [B, P, 3]``: the ground truth's hand points when the caller has them (else FK of ``q_true``)."""
        if hand_true is None:
            with torch.no_grad():
                hand_true = self.hand_points(q_true)
        c = self.condition(points, features)
        mu, logvar = self.encode(c, points, features, hand_true)
        z = mu + (0.5 * logvar).exp() * eps
        q = self.decode(c, z)
        hand = self.hand_points(q)
        return {"chamfer": chamfer(hand, hand_true), "kld": kld(mu, logvar), "q": q, "hand": hand}
