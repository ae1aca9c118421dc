"""The squeeze of a grasp: the finger joint targets the six-axis test closes towards (and the export's squeeze pose).

Three modes (``six_axis.squeeze``):

* ``uniform``: every inward-flexion joint at the grasp's angle + ``flex_extra``, clamped to the joint limits
  (ScaleADFG's +0.5 rad).
* ``balanced``: a per-grasp target whose drive torques press the hand onto the object with normal forces that
  cancel on it. Contacts are, per hand collision primitive, the object surface sample with the smallest primitive
  SDF (``kernels/primitives.py: prim_sdf_points_kernel``) when it is within ``squeeze_contact_gap``: point ``p_i``,
  inward object normal ``n_i``. Contacts on links that no joint moves (the palm) are passive: they only push back.
  Normal force magnitudes ``f`` minimise ``|W G f|²`` (``G``: the 6 × k grasp matrix, columns ``(n_i, (p_i − c) ×
  n_i)`` about the object's centre of mass ``c``; ``W`` scales the moment rows by ``1 / ρ``, ``ρ`` the RMS contact
  distance from ``c``) subject to ``f_i ≥ squeeze_force_min`` and ``Σ f_i = squeeze_force`` over the driven contacts
  and ``f_i ≥ 0`` on the passive ones (accelerated projected gradient, a fixed number of iterations: deterministic,
  batched in torch). The drive ``τ = joint_ke (q_target − q)`` balances the contact forces at equilibrium when
  ``τ = Σ_i J_iᵀ n_i f_i`` (``J_i``: the positional Jacobian of the link point at ``p_i``, torch autograd through
  :class:`~adfg_warp.hands.torch_fk.TorchHandFK`), so ``q_target = q + τ / joint_ke``; where a joint would move by
  more than ``squeeze_max_offset``, all forces of that grasp are scaled down together (the balance is kept) until it
  does not; then clamped to the limits.
  Joints of fingers without a contact hold the grasp's angle. docs/validation.md ("Why closing moves the object")
  has the measurements.
* ``contact``: a closing that stops at the object, then presses. Per finger (the links below one moved link whose
  parent no joint moves), its inward-flexion joints are closed together from the grasp in steps of
  :data:`CLOSE_STEP` up to ``squeeze_close_max`` until one of its collision primitives reaches the object surface
  (the smallest primitive SDF over the object samples crosses 0, interpolated between steps; 0 if it touches at the
  grasp); the target is that closing + ``squeeze_press`` on the finger's inward-flexion joints, clamped to the
  limits. Fingers already touching get only the press; fingers that never reach it close by ``squeeze_close_max``
  + the press.

Everything is in the object's canonical frame at its scale (the frame of ``q``, docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch
import warp as wp

from adfg_warp.errors import SimulationError
from adfg_warp.hands import layout
from adfg_warp.hands.fk import link_transforms
from adfg_warp.hands.model import HandModel, JointType
from adfg_warp.hands.torch_fk import TorchHandFK
from adfg_warp.kernels import primitives as prim_kernels
from adfg_warp.objects.model import sample_surface
from adfg_warp.usd.mass import object_mass_properties
from adfg_warp.validation.config import SQUEEZE_MODES

SURFACE_SAMPLES = 2048
"""Object surface samples the contacts are searched among."""
QP_ITERATIONS = 400
"""Projected-gradient iterations of the force distribution."""
CHUNK = 512
"""Hand poses per batch of the contact search (bounds the [chunk, samples, primitives] SDF buffer)."""
CLOSE_STEP = 0.02
"""Closing increment of the ``contact`` squeeze's search for the object [rad]."""


class SqueezeObject(NamedTuple):
    """What the balanced and contact squeezes need of one object at its scale (canonical frame, metres)."""

    points: np.ndarray
    """Area-weighted surface samples [N, 3] [m]."""
    normals: np.ndarray
    """Outward face normals at the samples [N, 3]."""
    com: np.ndarray
    """Centre of mass [3] [m] (uniform density, as the six-axis test's object body)."""


def squeeze_object(vertices: np.ndarray, faces: np.ndarray, scale: float = 1.0, *,
                   count: int = SURFACE_SAMPLES) -> SqueezeObject:
    """:class:`SqueezeObject` of a mesh (stored canonical vertices times ``scale``); deterministic (seed 0: the
    samples of the unscaled mesh, scaled)."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    points, normals, _ = sample_surface(v, f, np.zeros(len(f), np.int32), count, seed=0)
    com = object_mass_properties(v * float(scale), f).com
    return SqueezeObject(points * float(scale), normals, np.asarray(com, np.float64))


def uniform_targets(q: np.ndarray, flexion_dof: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                    flex_extra: float) -> np.ndarray:
    """Joint targets of the uniform squeeze, [B, dof] float64: grasp angles + ``flex_extra`` on the inward-flexion
    joints (``flexion_dof``: +1 / −1 / 0 per joint), clamped to ``[lower, upper]``."""
    return np.clip(layout.joints(q).astype(np.float64) + flex_extra * np.asarray(flexion_dof)[None, :], lower, upper)


def squeeze_targets(spec, q: np.ndarray, objects: Sequence[SqueezeObject] | None, grasp_object: np.ndarray | None,
                    cfg, device: str = "cpu") -> np.ndarray:
    """Finger joint targets [B, dof] float64 of grasps ``q [B, 9 + dof]`` per ``cfg.squeeze`` (a
    :class:`~adfg_warp.validation.config.SixAxisConfig`); ``objects[grasp_object[b]]`` is grasp ``b``'s object
    (unused by ``uniform``)."""
    from adfg_warp.usd.hand_arrays import hand_arrays_from_spec

    hand = hand_arrays_from_spec(spec)
    q = np.asarray(q).reshape(-1, layout.q_width(hand.dof_count))
    if cfg.squeeze == "uniform":
        return uniform_targets(q, hand.flexion_dof, hand.joint_lower, hand.joint_upper, cfg.flex_extra)
    if cfg.squeeze not in SQUEEZE_MODES:
        raise SimulationError(f"six_axis.squeeze = {cfg.squeeze!r}: use one of {', '.join(SQUEEZE_MODES)}")
    obj = np.asarray(grasp_object, np.int64).reshape(-1) if grasp_object is not None else None
    if objects is None or obj is None or obj.shape != (len(q),):
        raise SimulationError(f"the {cfg.squeeze} squeeze needs every grasp's object (squeeze_object) and its index")
    model = HandModel.from_spec(spec, device, point_count=1)
    tfk = TorchHandFK(model, dtype=torch.float64, device=wp.device_to_torch(device))
    finger = finger_of_link(tfk.link_parent, driven_links(tfk)) if cfg.squeeze == "contact" else None
    out = np.empty((len(q), hand.dof_count))
    for start in range(0, len(q), CHUNK):  # chunks of grasps: memory (object samples, trial poses) stays bounded
        rows = slice(start, start + CHUNK)
        chunk = [objects[o] for o in obj[rows]]
        out[rows] = (contact_targets(model, hand, finger, q[rows], chunk, cfg) if finger is not None
                     else _balanced(model, tfk, q[rows], chunk, cfg))
    return np.clip(out, hand.joint_lower, hand.joint_upper)


def driven_links(tfk: TorchHandFK) -> np.ndarray:
    """Per link, whether a joint moves it (a non-fixed joint on its chain to the root), [L] bool."""
    moved = np.zeros(tfk.link_count, dtype=bool)
    for link in range(1, tfk.link_count):  # parents come first
        moved[link] = moved[tfk.link_parent[link]] or tfk.link_type[link] != JointType.FIXED
    return moved


def finger_of_link(link_parent: Sequence[int], moved: np.ndarray) -> np.ndarray:
    """Per link, its finger: the index of the first moved link on its chain from the root (the finger's base link),
    −1 for links no joint moves (the palm), [L] int."""
    finger = np.full(len(link_parent), -1, dtype=np.int64)
    for link, parent in enumerate(link_parent):  # parents come first
        if moved[link]:
            finger[link] = finger[parent] if parent >= 0 and moved[parent] else link
    return finger


def finger_of_dof(hand, finger: np.ndarray) -> np.ndarray:
    """Per joint dof of ``hand`` (HandArrays), the finger of the link it moves (``finger``: :func:`finger_of_link`),
    [dof] int."""
    return np.array([finger[hand.dof_owner(d)] for d in range(hand.dof_count)], dtype=np.int64)


def contact_targets(model: HandModel, hand, finger: np.ndarray, q: np.ndarray, objects: list[SqueezeObject],
                    cfg) -> np.ndarray:
    """Joint targets [B, dof] float64 of the ``contact`` squeeze (module docstring) for grasps ``q [B, 9 + dof]``;
    ``finger``: :func:`finger_of_link`; ``objects[b]``: grasp ``b``'s object."""
    steps = int(np.ceil(cfg.squeeze_close_max / CLOSE_STEP - 1e-9))
    closing = np.linspace(0.0, cfg.squeeze_close_max, steps + 1)  # [K]
    flex = np.asarray(hand.flexion_dof, np.float64)
    base = layout.joints(np.asarray(q)).astype(np.float64)
    trial = np.repeat(np.asarray(q, np.float32)[:, None], len(closing), axis=1)  # [B, K, 9 + dof]
    layout.joints(trial)[:] = np.clip(base[:, None] + closing[None, :, None] * flex, hand.joint_lower,
                                      hand.joint_upper)
    trial = trial.reshape(-1, trial.shape[-1])
    points = np.stack([o.points for o in objects])
    per_pose = np.arange(len(trial)) // len(closing)
    sdf = np.concatenate([find_contacts(model, trial[rows], points[per_pose[rows]])[1].cpu().numpy()
                          for rows in (slice(s, s + CHUNK) for s in range(0, len(trial), CHUNK))])
    sdf = sdf.reshape(len(q), len(closing), -1).astype(np.float64)  # [B, K, C]
    prim_finger = finger[model.prim_link.numpy()]
    dof_finger = finger_of_dof(hand, finger)
    offset = np.zeros_like(base)
    for f in np.unique(prim_finger[prim_finger >= 0]):
        gap = sdf[:, :, prim_finger == f].min(axis=2)  # [B, K]: the finger's distance to the object
        reached = gap <= 0.0
        k = np.where(reached.any(axis=1), reached.argmax(axis=1), len(closing))
        before = np.clip(k - 1, 0, len(closing) - 1)
        after = np.clip(k, 0, len(closing) - 1)
        g0, g1 = np.take_along_axis(gap, before[:, None], 1)[:, 0], np.take_along_axis(gap, after[:, None], 1)[:, 0]
        fraction = np.clip(g0 / np.maximum(g0 - g1, 1e-12), 0.0, 1.0)
        at = np.where(k == 0, 0.0, np.where(k == len(closing), cfg.squeeze_close_max,
                                            closing[before] + fraction * (closing[after] - closing[before])))
        offset[:, dof_finger == f] = (at + cfg.squeeze_press)[:, None]
    return np.clip(base + offset * flex, hand.joint_lower, hand.joint_upper)


def find_contacts(model: HandModel, q: np.ndarray, points: np.ndarray, *, per_point: bool = False):
    """Per grasp and primitive, the object sample closest to (or deepest inside) the primitive: ``(index [B, C],
    sdf [B, C])`` torch tensors on the model's device (the caller keeps those with ``sdf`` below its gap); with
    ``per_point``, per grasp and sample the primitive closest to it instead (``[B, N]``)."""
    device = model.device
    qw = wp.array(np.asarray(q, np.float32), dtype=float, device=device)
    X = link_transforms(model, qw)
    pts = wp.array(np.asarray(points, np.float32), dtype=wp.vec3, device=device)
    B, N = pts.shape
    C = model.prim_link.shape[0]
    sdf = wp.empty((B, N, C), dtype=float, device=device)
    wp.launch(prim_kernels.prim_sdf_points_kernel, dim=(B, N, C),
              inputs=[model.prim_link, model.prim_type, model.prim_X_link, model.prim_size, X, pts],
              outputs=[sdf], device=device)
    value, index = wp.to_torch(sdf).min(dim=2 if per_point else 1)
    return index, value


def project_forces(v: torch.Tensor, driven: torch.Tensor, total: torch.Tensor, low: torch.Tensor) -> torch.Tensor:
    """Euclidean projection of ``v [B, C]`` onto ``{f_driven ≥ low, Σ f_driven = total; f_passive ≥ 0}`` per row
    (``driven [B, C]`` bool marks the driven contacts, inactive entries are ``False`` in both masks and must be
    masked by the caller); sort-based simplex projection on the driven entries."""
    big = torch.finfo(v.dtype).max / 4
    y = torch.where(driven, v - low[:, None], -big)
    u, _ = torch.sort(y, dim=1, descending=True)
    css = torch.cumsum(torch.where(u > -big, u, 0.0), dim=1) - (total - low * driven.sum(1))[:, None]
    k = torch.arange(1, v.shape[1] + 1, dtype=v.dtype, device=v.device)
    cond = (u - css / k > 0) & (u > -big)
    rho = (cond * torch.arange(v.shape[1], device=v.device)).amax(dim=1)
    theta = css.gather(1, rho[:, None])[:, 0] / (rho + 1).to(v.dtype)
    proj = torch.clamp(v - low[:, None] - theta[:, None], min=0.0) + low[:, None]
    return torch.where(driven, proj, torch.clamp(v, min=0.0))


def balance_forces(G: torch.Tensor, active: torch.Tensor, driven: torch.Tensor, total: float, low: float,
                   iterations: int = QP_ITERATIONS) -> torch.Tensor:
    """Normal force magnitudes ``f [B, C]`` minimising ``|G f|²`` (``G [B, 6, C]``) over the ``active`` contacts:
    ``driven`` ones ``≥ low`` summing to ``total``, passive ones ``≥ 0``; zero where inactive or where a grasp has no
    driven contact. FISTA with step ``1 / λ_max(GᵀG)`` (power iteration), ``iterations`` steps."""
    driven = driven & active
    n = driven.sum(1).to(G.dtype)
    has = n > 0
    G = G * active[:, None, :]
    total_t = torch.where(has, torch.full_like(n, total), torch.zeros_like(n))
    low_t = torch.where(has, torch.minimum(torch.full_like(n, low), total_t / n.clamp(min=1)), torch.zeros_like(n))
    H = G.transpose(1, 2) @ G
    x = torch.ones_like(n)[:, None].expand(-1, G.shape[2]).clone()
    for _ in range(30):  # power iteration for the Lipschitz constant
        x = (H @ x[..., None])[..., 0]
        x = x / x.norm(dim=1, keepdim=True).clamp(min=1e-30)
    lip = torch.einsum("bi,bij,bj->b", x, H, x).clamp(min=1e-12) * 1.01
    f = project_forces(torch.where(driven, (total_t / n.clamp(min=1))[:, None], 0.0), driven, total_t, low_t)
    f = f * active
    z, t = f.clone(), 1.0
    for _ in range(iterations):
        g = (H @ z[..., None])[..., 0]
        f_new = project_forces(z - g / lip[:, None], driven, total_t, low_t) * active
        t_new = 0.5 * (1.0 + (1.0 + 4.0 * t * t) ** 0.5)
        z = f_new + ((t - 1.0) / t_new) * (f_new - f)
        f, t = f_new, t_new
    return f * has[:, None]


def _balanced(model: HandModel, tfk: TorchHandFK, q: np.ndarray, objects: list[SqueezeObject], cfg) -> np.ndarray:
    """Balanced-squeeze joint targets of one chunk (unclamped), [B, dof]."""
    dev = tfk.joint_axis.device
    points = np.stack([o.points for o in objects])
    index, sdf = find_contacts(model, q, points)
    index, sdf = index.to(dev), sdf.to(dev)
    B = len(q)
    rows = torch.arange(B, device=dev)[:, None]
    pts = torch.as_tensor(points, dtype=torch.float64, device=dev)[rows, index]  # [B, C, 3]
    nrm = -torch.as_tensor(np.stack([o.normals for o in objects]), dtype=torch.float64, device=dev)[rows, index]
    com = torch.as_tensor(np.stack([o.com for o in objects]), dtype=torch.float64, device=dev)
    active = sdf.to(torch.float64) < cfg.squeeze_contact_gap
    prim_link = torch.as_tensor(model.prim_link.numpy().astype(np.int64), device=dev)
    driven = torch.as_tensor(driven_links(tfk), device=dev)[prim_link][None, :].expand(B, -1)
    arm = pts - com[:, None, :]
    rho = ((arm.square().sum(-1) * active).sum(1) / active.sum(1).clamp(min=1)).sqrt().clamp(min=1e-3)
    G = torch.cat([nrm, torch.linalg.cross(arm, nrm) / rho[:, None, None]], dim=2).transpose(1, 2)  # [B, 6, C]
    f = balance_forces(G, active, driven, cfg.squeeze_force, cfg.squeeze_force_min)
    force = (f[..., None] * nrm).detach()  # on the object, at p_i [B, C, 3]
    q_t = torch.as_tensor(np.asarray(q, np.float64), device=dev).requires_grad_(True)
    pos, rot = tfk(q_t)
    with torch.no_grad():
        pos0, rot0 = pos[rows, prim_link[None, :]], rot[rows, prim_link[None, :]]
        local = (rot0.transpose(-1, -2) @ (pts - pos0)[..., None])[..., 0]
    x = pos[rows, prim_link[None, :]] + (rot[rows, prim_link[None, :]] @ local[..., None])[..., 0]
    (grad,) = torch.autograd.grad((force * x).sum(), q_t)
    offset = layout.joints(grad) / cfg.joint_ke
    largest = offset.abs().amax(dim=1, keepdim=True)
    offset = offset * torch.clamp(cfg.squeeze_max_offset / largest.clamp(min=1e-12), max=1.0)  # same f, scaled down
    return (layout.joints(q_t.detach()) + offset).cpu().numpy()
