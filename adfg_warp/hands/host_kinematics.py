"""Host (NumPy, float64) kinematics and geometry of a hand spec for the tools that read a hand on the CPU: link poses
for joint angles by name, postures along the flexion joints, the signed distance to a link's primitives, rays cast
onto them and the self-collision pairs of a posture (``hands import --auto-anchors``, ``hands preview``)."""

from __future__ import annotations

import numpy as np

from adfg_warp.hands.sampling import primitive_sdf, sample_surface
from adfg_warp.hands.spec_types import HandSpec
from adfg_warp.rotations import matrix_from_axis_angle, quat_to_matrix


class Kinematics:
    """Host FK of a spec (float64): link rotations/positions in the root frame for joint angles by name."""

    def __init__(self, spec: HandSpec):
        self.spec = spec
        self.index = {n: i for i, n in enumerate(spec.link_names)}
        self.parent = [-1] + [self.index[spec.parent_joint(link.name).parent] for link in spec.links[1:]]
        self.joint = [None] + [spec.parent_joint(link.name) for link in spec.links[1:]]

    def rest(self) -> dict[str, float]:
        """0 clamped into every independent joint's limits."""
        return {n: float(np.clip(0.0, self.spec.joint(n).lower, self.spec.joint(n).upper)) for n in self.spec.dof_names}

    def poses(self, angles: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """``(R [L, 3, 3], p [L, 3])`` of every link frame."""
        L = len(self.spec.links)
        rot, pos = np.zeros((L, 3, 3)), np.zeros((L, 3))
        rot[0] = np.eye(3)
        for li in range(1, L):
            j, pi = self.joint[li], self.parent[li]
            r = rot[pi] @ quat_to_matrix(j.quat)
            p = pos[pi] + rot[pi] @ np.asarray(j.xyz)
            if j.movable:
                q = angles[j.mimic.joint] * j.mimic.scale + j.mimic.offset if j.mimic else angles[j.name]
                if j.type == "revolute":
                    r = r @ matrix_from_axis_angle(j.axis, q)
                else:
                    p = p + r @ (np.asarray(j.axis) * q)
            rot[li], pos[li] = r, p
        return rot, pos

    def subtree(self, link: str) -> list[str]:
        """``link`` and every link below it."""
        out, frontier = [link], [link]
        while frontier:
            node = frontier.pop()
            kids = [j.child for j in self.spec.joints if j.parent == node]
            out += kids
            frontier += kids
        return out

    def chain(self, link: str) -> list[int]:
        """Link indices from the root's child down to ``link``."""
        out, li = [], self.index[link]
        while li > 0:
            out.append(li)
            li = self.parent[li]
        return out[::-1]


def flexed_angles(spec: HandSpec, rest: dict[str, float], frac: float,
                  flexion: list[tuple[str, float]] | None = None) -> dict[str, float]:
    """``rest`` with every flexion joint (the spec's, or ``flexion``) moved ``frac`` of the way to its closing limit
    (the posture ``synthesis.init.pregrasp_joints`` builds on the device)."""
    angles = dict(rest)
    for name, sign in spec.flexion if flexion is None else flexion:
        j = spec.joint(name)
        target = j.upper if sign > 0 else j.lower
        angles[name] += frac * (target - angles[name])
    return angles


def link_sdf(spec: HandSpec, li: int, points: np.ndarray) -> np.ndarray:
    """Signed distance [m] of link-frame ``points [N, 3]`` to the union of link ``li``'s primitives."""
    out = np.full(len(points), np.inf)
    for prim in spec.links[li].collision:
        local = (points - np.asarray(prim.xyz)) @ quat_to_matrix(prim.quat)
        out = np.minimum(out, primitive_sdf(prim.type, prim.size, local))
    return out


def cast_rays(spec: HandSpec, li: int, origins: np.ndarray, direction: np.ndarray) -> list[np.ndarray | None]:
    """Where rays from ``origins [N, 3]`` along ``direction`` (link frame of ``li``) first meet its primitives
    (sphere tracing; ``None`` for a ray that misses them within 10 cm)."""
    p, travelled = np.array(origins, dtype=np.float64), np.zeros(len(origins))
    for _ in range(200):
        d = link_sdf(spec, li, p)
        step = np.where((d > 1e-7) & (travelled < 0.1), d, 0.0)
        if not step.any():
            break
        p, travelled = p + step[:, None] * direction, travelled + step
    hit = np.abs(link_sdf(spec, li, p)) < 1e-6
    return [q if h else None for q, h in zip(p, hit)]


def self_collision_pairs(spec: HandSpec, kin: Kinematics, rot: np.ndarray, pos: np.ndarray,
                         file_excludes: tuple[tuple[str, str], ...] = (), depth: float = 0.001) -> list[list[str]]:
    """Link pairs to ignore in self-collision, in link order: non-adjacent links whose primitives interpenetrate by
    more than ``depth`` [m] in the posture ``(rot, pos)``, plus the file's own exclusions between links two joints
    apart."""
    link, local, _ = sample_surface(spec, point_density=2.0e4, seed=1)
    world = np.einsum("nij,nj->ni", rot[link], local) + pos[link]

    def penetrates(points: np.ndarray, li: int) -> bool:
        return bool(len(points)) and bool((link_sdf(spec, li, (points - pos[li]) @ rot[li]) < -depth).any())

    adjacent = {frozenset((li, kin.parent[li])) for li in range(1, len(spec.links))}
    out = set()
    for a in range(len(spec.links)):
        for b in range(a + 1, len(spec.links)):
            if frozenset((a, b)) in adjacent or not spec.links[a].collision or not spec.links[b].collision:
                continue
            if penetrates(world[link == a], b) or penetrates(world[link == b], a):
                out.add((spec.links[a].name, spec.links[b].name))
    index = kin.index
    for a, b in file_excludes:
        if a in index and b in index and _tree_distance(kin, index[a], index[b]) == 2:
            out.add(tuple(sorted((a, b), key=index.get)))
    return [list(p) for p in sorted(out, key=lambda p: (index[p[0]], index[p[1]]))]


def _tree_distance(kin: Kinematics, a: int, b: int) -> int:
    """Joints between links ``a`` and ``b`` along the tree."""
    up_a = [a]
    while up_a[-1] > 0:
        up_a.append(kin.parent[up_a[-1]])
    steps = 0
    while b not in up_a:
        b, steps = kin.parent[b], steps + 1
    return steps + up_a.index(b)
