"""Category codes shared by the kernels and the host code: joint and collision-primitive types (``IntEnum``).

The one definition of each code (docs/conventions.md). Kernels read them as ``wp.constant``s derived from these
enums (``kernels/primitives.py``, ``kernels/rotation.py``); host code imports the enums (also re-exported by
``adfg_warp.hands.model``). The lower-case member names are the spellings of the hand-spec YAML (``type: capsule``).
"""

from __future__ import annotations

import enum


class JointType(enum.IntEnum):
    """Joint type codes of ``link_joint_type`` / ``fk_chain_type``."""

    FIXED = 0
    REVOLUTE = 1
    PRISMATIC = 2


class PrimType(enum.IntEnum):
    """Collision-primitive type codes of ``prim_type``; sizes per type in ``prim_size`` (docs/conventions.md)."""

    SPHERE = 0
    """``(radius, 0, 0)`` [m]."""
    CAPSULE = 1
    """``(radius, half_height, 0)`` [m], segment along the primitive's local z."""
    BOX = 2
    """Half extents ``(hx, hy, hz)`` [m]."""


def spec_name(code: enum.IntEnum) -> str:
    """The hand-spec YAML spelling of a code (``PrimType.CAPSULE`` → ``"capsule"``)."""
    return code.name.lower()
