"""Loading the project's USD assets into a Newton ``ModelBuilder`` and mapping Newton indices back to ours.

``add_usd`` orders bodies and joints by its own traversal, so every consumer maps by prim path: link ``l`` of hand
``h`` is the body labelled ``/<h>/links/<link>``, dof ``d`` is the joint labelled ``/<h>/joints/<dof name>``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adfg_warp.errors import SimulationError
from adfg_warp.kernels.enums import JointType
from adfg_warp.usd.hand_arrays import HandArrays


@dataclass(frozen=True)
class HandIndexMap:
    """Indices of one loaded hand inside a Newton builder (one world, before ``replicate``)."""

    link_body: np.ndarray
    """Newton body index of each link, shape [L], int64."""
    dof_coord: np.ndarray
    """Index into ``joint_q`` / ``joint_target_q`` of each independent dof, shape [D], int64."""
    dof_qd: np.ndarray
    """Index into ``joint_qd`` / ``joint_target_ke`` / ``joint_target_kd`` of each dof, shape [D], int64."""
    link_coord: np.ndarray
    """Index into ``joint_q`` of the joint moving each link (−1 for fixed joints and the root), shape [L]."""
    body_shapes: dict
    """Newton body index → list of its shape indices."""


def add_hand_usd(builder, stage, hand: HandArrays, *, xform=None) -> HandIndexMap:
    """Add a hand stage written by :func:`~adfg_warp.usd.convert.write_hand_usd` with a fixed root and without
    self-collisions; return its :class:`HandIndexMap`."""
    body_start = builder.body_count
    joint_start = builder.joint_count
    shape_start = builder.shape_count
    kwargs = {} if xform is None else {"xform": xform}
    builder.add_usd(stage, floating=False, enable_self_collisions=False, load_visual_shapes=False, **kwargs)
    body_of = {label: i for i, label in enumerate(builder.body_label) if i >= body_start}
    link_body = []
    for name in hand.link_names:
        path = f"/{hand.name}/links/{name}"
        if path not in body_of:
            raise SimulationError(f"USD hand {hand.name!r}: body {path} missing after add_usd; regenerate the asset "
                                  "with tools/convert_usd.py")
        link_body.append(body_of[path])
    joint_of = {label: i for i, label in enumerate(builder.joint_label) if i >= joint_start}
    dof_coord, dof_qd = [], []
    for name in hand.dof_names:
        path = f"/{hand.name}/joints/{name}"
        if path not in joint_of:
            raise SimulationError(f"USD hand {hand.name!r}: joint {path} missing after add_usd")
        j = joint_of[path]
        dof_coord.append(builder.joint_q_start[j])
        dof_qd.append(builder.joint_qd_start[j])
    link_coord = np.full(hand.link_count, -1, dtype=np.int64)
    for l in range(1, hand.link_count):
        name = hand.joint_names[l]
        j = joint_of.get(f"/{hand.name}/joints/{name}")
        if j is not None and int(hand.link_joint_type[l]) != JointType.FIXED:
            link_coord[l] = builder.joint_q_start[j]
    body_shapes: dict[int, list[int]] = {}
    for s in range(shape_start, builder.shape_count):
        body_shapes.setdefault(int(builder.shape_body[s]), []).append(s)
    return HandIndexMap(np.array(link_body, dtype=np.int64), np.array(dof_coord, dtype=np.int64),
                        np.array(dof_qd, dtype=np.int64), link_coord, body_shapes)


def add_object_usd(builder, stage, *, xform=None) -> tuple[int, list[int]]:
    """Add an object stage written by :func:`~adfg_warp.usd.convert.write_object_usd` as a free body; return
    ``(body index, shape indices)``."""
    body_start = builder.body_count
    shape_start = builder.shape_count
    kwargs = {} if xform is None else {"xform": xform}
    builder.add_usd(stage, floating=True, load_visual_shapes=False, **kwargs)
    if builder.body_count != body_start + 1:
        raise SimulationError(f"object USD added {builder.body_count - body_start} bodies; expected exactly 1")
    return body_start, list(range(shape_start, builder.shape_count))
