"""Hand descriptions as data: the frozen ``HandSpec`` dataclasses (what a spec holds; docs/hands.md).

A spec holds the kinematic tree (links in topological order, one joint per non-root link), collision primitives per
link, surface-point sampling settings, self-collision ignore pairs, and the named sets the grasp pipeline needs:
grasp anchors (A_H_G), functional fingers with their anchors (A_H_F) and initialization axes (GF, FA), force-closure
contact candidates, and inward-flexion joints. Built by ``hands/spec_parse.py``; import from ``adfg_warp.hands.spec``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from adfg_warp.errors import HandSpecError
from adfg_warp.kernels.enums import JointType, PrimType, spec_name

__all__ = ["JOINT_TYPES", "PRIM_TYPES", "FunctionalFinger", "GFAxis", "HandSpec", "Interop", "JointSpec", "LinkPoint",
           "LinkSpec", "Mimic", "Primitive", "Quat", "SurfaceSampling", "Vec3"]

JOINT_TYPES = tuple(spec_name(t) for t in JointType)
"""YAML spellings of :class:`~adfg_warp.kernels.enums.JointType` (``fixed``, ``revolute``, ``prismatic``)."""
PRIM_TYPES = tuple(spec_name(t) for t in PrimType)
"""YAML spellings of :class:`~adfg_warp.kernels.enums.PrimType` (``sphere``, ``capsule``, ``box``)."""

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class Primitive:
    """A collision primitive attached to a link."""

    type: str
    """``sphere``, ``capsule`` (segment along the local z axis) or ``box``."""
    size: Vec3
    """sphere ``(radius, 0, 0)``, capsule ``(radius, half_height, 0)``, box half extents ``(hx, hy, hz)`` [m]."""
    xyz: Vec3 = (0.0, 0.0, 0.0)
    """Primitive origin in the link frame [m]."""
    quat: Quat = (0.0, 0.0, 0.0, 1.0)
    """Primitive orientation in the link frame, ``(x, y, z, w)``."""
    point_count: int | None = None
    """Surface samples on this primitive; ``None``: from the hand's ``surface`` density/count."""


@dataclass(frozen=True)
class LinkSpec:
    """A rigid link: collision primitives and, optionally, explicit surface samples (e.g. from a vendor mesh)."""

    name: str
    collision: tuple[Primitive, ...] = ()
    """Collision primitives in the link frame."""
    surface_points: tuple[Vec3, ...] | None = None
    """Explicit surface samples in the link frame [m]; when set they replace sampling on the primitives."""
    surface_normals: tuple[Vec3, ...] | None = None
    """Outward unit normals of ``surface_points``, same length."""


@dataclass(frozen=True)
class Mimic:
    """Coupling of a joint to another one: ``angle = scale · angle(joint) + offset``."""

    joint: str
    scale: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class JointSpec:
    """A joint between ``parent`` and ``child``; the child link frame is the joint frame."""

    name: str
    type: str
    """``fixed``, ``revolute`` or ``prismatic``."""
    parent: str
    child: str
    xyz: Vec3 = (0.0, 0.0, 0.0)
    """Joint origin in the parent link frame [m]."""
    quat: Quat = (0.0, 0.0, 0.0, 1.0)
    """Joint orientation in the parent link frame, ``(x, y, z, w)``."""
    axis: Vec3 = (0.0, 0.0, 1.0)
    """Unit motion axis in the joint frame."""
    lower: float = 0.0
    """Lower limit [rad or m]."""
    upper: float = 0.0
    """Upper limit [rad or m]."""
    mimic: Mimic | None = None
    """Coupling to an independent joint; mimic joints are not grasp parameters."""

    @property
    def movable(self) -> bool:
        return self.type != "fixed"


@dataclass(frozen=True)
class LinkPoint:
    """A point (and optionally a unit direction) in a named link frame."""

    link: str
    xyz: Vec3
    """Position in the link frame [m]."""
    normal: Vec3 | None = None
    """Unit direction in the link frame (outward normal for contacts, force direction for FA axes)."""


@dataclass(frozen=True)
class GFAxis:
    """Hand GF axis option: from the grasp centre ``start`` to the functional contact ``end``."""

    name: str
    start: LinkPoint
    end: LinkPoint


@dataclass(frozen=True)
class FunctionalFinger:
    """A finger that may press the object's functional part."""

    name: str
    """Finger name, e.g. ``index``, ``middle``, ``thumb``."""
    anchors: tuple[LinkPoint, ...]
    """Functional anchors A_H_F: a few points on the fingertip pad."""
    gf: tuple[GFAxis, ...]
    """GF axis options (the thumb has three)."""
    fa: LinkPoint
    """Force-application axis: a fingertip point and the direction (``normal``) the finger pushes in."""


@dataclass(frozen=True)
class SurfaceSampling:
    """How many surface points ``HandModel`` samples on the collision primitives."""

    density: float = 12000.0
    """Points per m² of primitive surface."""
    count: int | None = None
    """Total point count; when set it overrides ``density`` (distributed by area)."""
    min_per_primitive: int = 4
    """Lower bound per primitive so that small primitives are still covered."""


@dataclass(frozen=True)
class Interop:
    """How this hand's grasps are written in another tool's hand model (``interop:`` section, docs/dataset.md)."""

    format: str
    """The tool's export format (``dexgraspbench``, ``dexgraspnet``)."""
    hand: str
    """The tool's name of the hand (e.g. DexGraspBench's ``hand=shadow``)."""
    root_xyz: Vec3
    """Origin of our root link in the tool's root frame [m]."""
    root_quat: Quat
    """Orientation of our root link in the tool's root frame, ``(x, y, z, w)``."""
    joints: tuple[tuple[str, str], ...]
    """``(tool joint name, our joint name)`` in the tool's joint order."""
    flip: tuple[str, ...] = ()
    """Our joints whose angle the tool measures with the opposite sign."""
    links: tuple[tuple[str, str], ...] = ()
    """``(tool body name, our link name)`` of the bodies both models define (checks, docs)."""


@dataclass(frozen=True)
class HandSpec:
    """A complete hand description (see the module docstring). Build with :func:`load_hand_spec` or
    :func:`spec_from_dict`; both validate."""

    name: str
    root: str
    """Root link (its frame is the wrist pose of a grasp)."""
    links: tuple[LinkSpec, ...]
    """Links in topological order, ``links[0]`` is the root."""
    joints: tuple[JointSpec, ...]
    """One joint per non-root link, in the order of ``links[1:]``."""
    surface: SurfaceSampling = field(default_factory=SurfaceSampling)
    collision_ignore: tuple[tuple[str, str], ...] = ()
    """Link pairs whose primitives never count as self-collision (adjacent links are always ignored)."""
    anchor_grasp: tuple[LinkPoint, ...] = ()
    """Grasp anchors A_H_G (palm and inner surfaces of the non-functional fingers)."""
    functional: tuple[FunctionalFinger, ...] = ()
    contacts: tuple[LinkPoint, ...] = ()
    """Force-closure contact candidates; ``normal`` points out of the hand."""
    flexion: tuple[tuple[str, float], ...] = ()
    """Inward-flexion joints and the sign (+1/−1) of the angle change that closes the hand."""
    interop: tuple[Interop, ...] = ()
    """Conversions to other tools' hand models, one per export format."""
    synthesis: dict = field(default_factory=dict, compare=False, hash=False)
    """The hand's ``synthesis:`` section: a partial ``configs/synth.yaml`` merged over it for this hand (init posture,
    weights, filters); empty: the defaults."""
    source: str = "<memory>"
    """File the spec came from (used in error messages)."""
    description: str = ""

    @property
    def link_names(self) -> list[str]:
        return [link.name for link in self.links]

    @property
    def dof_names(self) -> list[str]:
        """Independent joint names in grasp-parameter order (``q[:, 9:]``)."""
        return [j.name for j in self.joints if j.movable and j.mimic is None]

    @property
    def dof_count(self) -> int:
        return len(self.dof_names)

    def link(self, name: str) -> LinkSpec:
        for link in self.links:
            if link.name == name:
                return link
        raise HandSpecError(f"{self.source}: no link named {name!r}")

    def joint(self, name: str) -> JointSpec:
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise HandSpecError(f"{self.source}: no joint named {name!r}")

    def parent_joint(self, link: str) -> JointSpec | None:
        for joint in self.joints:
            if joint.child == link:
                return joint
        return None
