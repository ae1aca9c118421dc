"""Mass properties for the USD assets: hand links from their collision primitives, objects from their closed mesh
(uniform density; NumPy float64).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adfg_warp.errors import HandSpecError
from adfg_warp.kernels.enums import PrimType
from adfg_warp.rotations import matrix_to_quat, quat_to_matrix
from adfg_warp.usd.hand_arrays import HandArrays


def _primitive_mass_inertia(ptype: int, size: np.ndarray, density: float) -> tuple[float, np.ndarray]:
    """Mass [kg] and inertia tensor about the primitive's centre in its own frame [kg m²]."""
    if ptype == PrimType.SPHERE:
        r = size[0]
        m = density * 4.0 / 3.0 * np.pi * r**3
        return m, np.eye(3) * 0.4 * m * r * r
    if ptype == PrimType.CAPSULE:
        r, hh = size[0], size[1]
        h = 2.0 * hh
        mc = density * np.pi * r * r * h
        ms = density * 4.0 / 3.0 * np.pi * r**3
        izz = mc * r * r / 2.0 + ms * 0.4 * r * r
        ixx = mc * (h * h / 12.0 + r * r / 4.0) + ms * (0.4 * r * r + h * h / 4.0 + 3.0 * h * r / 8.0)
        return mc + ms, np.diag([ixx, ixx, izz])
    if ptype == PrimType.BOX:
        a, b, c = 2.0 * size
        m = density * a * b * c
        return m, np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 12.0
    raise HandSpecError(f"prim_type {ptype}: expected one of {', '.join(f'{t.name} = {int(t)}' for t in PrimType)}")


def link_mass_properties(hand: HandArrays, link: int, density: float, min_mass: float = 1e-3):
    """Mass [kg], centre of mass [m] (link frame), principal moments [kg m²] and principal-axes quaternion of one
    link from its collision primitives. A link without primitives gets ``min_mass`` as a 1 cm sphere."""
    prims = np.nonzero(hand.prim_link == link)[0]
    masses, coms, inertias = [], [], []
    for c in prims:
        m, I = _primitive_mass_inertia(int(hand.prim_type[c]), hand.prim_size[c], density)
        R = quat_to_matrix(hand.prim_X_link[c, 3:])
        masses.append(m)
        coms.append(hand.prim_X_link[c, :3])
        inertias.append(R @ I @ R.T)
    if not masses:
        r = 0.01
        return min_mass, np.zeros(3), np.full(3, 0.4 * min_mass * r * r), np.array([0.0, 0.0, 0.0, 1.0])
    total = float(np.sum(masses))
    com = np.sum([m * c for m, c in zip(masses, coms)], axis=0) / total
    I = np.zeros((3, 3))
    for m, c, Ic in zip(masses, coms, inertias):
        d = c - com
        I += Ic + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    if total < min_mass:
        I *= min_mass / total
        total = min_mass
    moments, axes = np.linalg.eigh(0.5 * (I + I.T))
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return total, com, np.maximum(moments, 1e-12), matrix_to_quat(axes, arithmetic="scalar")


@dataclass(frozen=True)
class ObjectMassProperties:
    """Mass properties of an object body in its canonical frame."""

    mass: float
    com: np.ndarray
    """Centre of mass [m], shape [3]."""
    moments: np.ndarray
    """Principal moments of inertia [kg m²], shape [3]."""
    axes: np.ndarray
    """Principal axes as a quaternion (x, y, z, w)."""


def object_mass_properties(vertices: np.ndarray, faces: np.ndarray, mass: float = 1.0) -> ObjectMassProperties:
    """Uniform-density mass properties of a closed mesh scaled to ``mass`` [kg] (divergence theorem). When the
    mesh is not closed (signed volume ≤ 0 or tiny), the solid box of its bounds is used instead."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))  # 6 × signed tetra volume
    volume = det.sum() / 6.0
    lo, hi = v.min(axis=0), v.max(axis=0)
    box_volume = float(np.prod(np.maximum(hi - lo, 1e-9)))
    if volume <= 1e-3 * box_volume:
        ext = hi - lo
        I = np.diag([ext[1] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[1] ** 2]) * mass / 12.0
        return ObjectMassProperties(mass, 0.5 * (lo + hi), np.diag(I).copy(), np.array([0.0, 0.0, 0.0, 1.0]))
    com = ((a + b + c) * det[:, None]).sum(axis=0) / (24.0 * volume)
    # Second moments ∫ x_i x_j dV over the tetrahedra (origin, a, b, c).
    S = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            S[i, j] = np.sum(det * (2 * (a[:, i] * a[:, j] + b[:, i] * b[:, j] + c[:, i] * c[:, j])
                                    + a[:, i] * b[:, j] + a[:, j] * b[:, i] + a[:, i] * c[:, j]
                                    + a[:, j] * c[:, i] + b[:, i] * c[:, j] + b[:, j] * c[:, i])) / 120.0
    density = mass / volume
    S = S * density - mass * np.outer(com, com)  # central second moments
    I = np.trace(S) * np.eye(3) - S
    moments, axes = np.linalg.eigh(0.5 * (I + I.T))
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return ObjectMassProperties(mass, com, np.maximum(moments, 1e-12), matrix_to_quat(axes, arithmetic="scalar"))
