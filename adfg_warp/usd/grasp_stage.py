"""Grasp datasets as USD stages: one stage per object, the hand articulation posed per grasp, one grasp per frame.

Each ``OUT/<object>.usda`` (Z-up, metres) holds

* ``/World/object/mesh``: the object's stored (canonical) mesh with a ``displayColor`` primvar per face (uniform
  interpolation; grey / blue / red for other / grasp / functional parts, as the preview PNG) and ``adfg:faceLabel``;
  ``/World/object`` carries the grasp's ``scale_factor`` as a time-sampled ``xformOp:scale``;
* ``/World/hand``: a *reference* to the hand articulation in ``usd_assets/<hand>.usda`` (not a copy); every link's
  ``xformOp:translate`` / ``xformOp:orient`` is time-sampled with our FK of the grasp at that frame, in the object's
  frame; ``adfg:jointAngles`` (float[], order ``adfg:jointNames``) and ``adfg:wristTranslation`` /
  ``adfg:wristOrient`` are time-sampled there too;
* ``/World/grasp``: the grasp's metadata as time-sampled custom attributes (``adfg:row``, ``adfg:d_g``, ``adfg:d_f``,
  ``adfg:d_ip``, ``adfg:d_sp`` [m], ``adfg:accepted``, ``adfg:validated``, ``adfg:success``, ``adfg:funcSuccess``)
  and, when any selected grasp was validated, ``adfg:SR`` / ``adfg:SR_func`` over the stage's validated grasps.
  Time samples, not per-frame customData: usdview's attribute panel shows a time-sampled attribute's value at the
  current frame, while customData is one static dictionary per prim.

Frame ``k`` (time code ``k``) is the stage's ``k``-th selected grasp. When the dataset's hand spec differs from the
packaged asset (a custom hand), its articulation is written once as ``OUT/<hand>.usda`` and referenced instead.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import DatasetError
from adfg_warp.hands.spec import HandSpec, spec_from_attrs
from adfg_warp.objects.asset import PartLabel

PART_COLOURS = {int(PartLabel.OTHER): (0.75, 0.75, 0.75), int(PartLabel.GRASP): (0.35, 0.55, 0.85),
                int(PartLabel.FUNCTIONAL): (0.95, 0.35, 0.2)}
"""Display colour per part label (the preview PNG's): other grey, grasp blue, functional red-orange."""
UNKNOWN_COLOUR = (0.5, 0.5, 0.5)
HAND_COLOUR, HAND_OPACITY = (0.93, 0.78, 0.6), 0.45
METRICS = ("d_g", "d_f", "d_ip", "d_sp")
_FIELDS = ["q", "object_index", "scale_factor", "wrist_translation", "wrist_quat", "joint_angles", "accepted",
           "validated", "valid_success", "valid_func_success", *METRICS]
_FLAGS = {"accepted": "accepted", "validated": "validated", "success": "valid_success"}


def select_rows(text: str | None, g: dict[str, np.ndarray]) -> np.ndarray:
    """Rows picked by ``--select``: comma-separated row ranges ``a:b`` (half-open, either end optional), single rows
    and the words ``accepted``, ``validated``, ``success`` (rows with that flag set). Ranges/rows are united, words
    intersect the result (``0:100,accepted`` = accepted rows among the first 100). ``None``: every accepted row."""
    count = len(g["accepted"])
    if text is None or not text.strip():
        return np.flatnonzero(g["accepted"])
    picked = np.zeros(count, bool)
    ranges = False
    flags = np.ones(count, bool)
    for token in (t.strip() for t in text.split(",")):
        if token in _FLAGS:
            flags &= g[_FLAGS[token]].astype(bool)
        elif re.fullmatch(r"\d*:\d*", token):
            a, b = token.split(":")
            picked[int(a or 0):int(b) if b else count] = True
            ranges = True
        elif re.fullmatch(r"\d+", token):
            if int(token) >= count:
                raise DatasetError(f"--select {text!r}: row {token} is out of range (the dataset has {count} rows)")
            picked[int(token)] = True
            ranges = True
        else:
            raise DatasetError(f"--select {text!r}: cannot read {token!r}; use row ranges a:b, rows, or "
                               f"{', '.join(_FLAGS)} separated by commas")
    return np.flatnonzero((picked if ranges else np.ones(count, bool)) & flags)


@dataclass
class GraspSelection:
    """Selected grasps of a dataset with their link poses (float64 FK in the object's frame)."""

    path: Path
    spec: HandSpec
    rows: np.ndarray
    """Dataset rows, shape [N]."""
    grasps: dict[str, np.ndarray]
    """The ``_FIELDS`` columns restricted to ``rows``."""
    link_pos: np.ndarray
    """Link positions [m], shape [N, L, 3]."""
    link_quat: np.ndarray
    """Link orientations, quaternions (x, y, z, w), shape [N, L, 4]."""
    objects: dict[str, np.ndarray]
    joint_names: list[str]


def load_selection(path: str | Path, select: str | None) -> GraspSelection:
    """Read a dataset's selected grasps and run FK on them (host, float64); raises when nothing is selected."""
    import torch

    from adfg_warp.hands.torch_fk import TorchHandFK
    from adfg_warp.rotations import matrix_to_quat

    store = GraspStore.open(path)
    attrs = store.attrs()
    g = store.read_grasps(_FIELDS)
    rows = select_rows(select, g)
    if len(rows) == 0:
        raise DatasetError(f"{path}: --select {select or 'accepted (the default)'} picks no grasp out of "
                           f"{len(g['accepted'])}; choose rows with e.g. --select 0:10")
    spec = spec_from_attrs(attrs, path)
    fk = TorchHandFK.from_spec(spec, point_count=1, dtype=torch.float64)
    sel = {k: v[rows] for k, v in g.items()}
    with torch.no_grad():
        pos, rot = fk(torch.as_tensor(sel["q"], dtype=torch.float64))
    quat = matrix_to_quat(rot.numpy().reshape(-1, 3, 3)).reshape(len(rows), -1, 4)
    return GraspSelection(Path(path), spec, rows, sel, pos.numpy(), quat, store.read_objects(),
                          list(attrs["joint_names"]))


def usd_assets_dir() -> Path:
    """The packaged hand articulations: ``adfg_warp/usd_assets/`` in a wheel, the repository's ``usd_assets/`` in a
    source or editable checkout."""
    import adfg_warp

    here = Path(adfg_warp.__file__).resolve().parent
    return here / "usd_assets" if (here / "usd_assets").is_dir() else here.parent / "usd_assets"


def hand_asset(spec: HandSpec, out: Path) -> Path:
    """The hand articulation to reference: the packaged ``usd_assets/<hand>.usda`` when the dataset's spec writes
    exactly that file, else ``out/<hand>.usda`` written from the dataset's spec."""
    from adfg_warp.usd.convert import hand_to_usd

    stage = hand_to_usd(spec)  # held: the layer lives as long as its stage
    text = stage.GetRootLayer().ExportToString()
    packaged = usd_assets_dir() / f"{spec.name}.usda"
    if packaged.is_file() and packaged.read_text() == text:
        return packaged.resolve()
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{spec.name}.usda"
    hand_to_usd(spec, target)
    return target.resolve()


def stage_name(name: str) -> str:
    """``name`` with every character a USD prim name or file name may not hold replaced by ``_``."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def new_grasp_stage(target: Path, frames: int, *, per_second: float = 1.0):
    """A new Z-up, metres stage at ``target`` with ``/World`` (its default prim) and time codes ``0 … frames − 1``
    played at ``per_second`` time codes a second; returns ``(stage, world prim)``."""
    from pxr import UsdGeom

    from adfg_warp.usd.convert import _new_stage

    stage = _new_stage(target)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(max(frames - 1, 0))
    stage.SetTimeCodesPerSecond(per_second)
    stage.SetFramesPerSecond(per_second)
    world = UsdGeom.Xform.Define(stage, "/World").GetPrim()
    stage.SetDefaultPrim(world)
    return stage, world


def define_object_mesh(stage, path: str, vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray):
    """``UsdGeom.Mesh`` at ``path``: triangles, a uniform ``displayColor`` per face from its part label
    (:data:`PART_COLOURS`) and the labels as ``adfg:faceLabel``."""
    from pxr import Sdf, UsdGeom, Vt

    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(vertices, np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(np.asarray(faces, np.int32).reshape(-1)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    colours = np.array([PART_COLOURS.get(int(lab), UNKNOWN_COLOUR) for lab in labels], np.float32).reshape(-1, 3)
    mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.uniform).Set(Vt.Vec3fArray.FromNumpy(colours))
    mesh.GetPrim().CreateAttribute("adfg:faceLabel", Sdf.ValueTypeNames.IntArray).Set(
        Vt.IntArray.FromNumpy(np.asarray(labels, np.int32)))
    return mesh


def define_hand(stage, path: str, asset: Path, spec: HandSpec) -> list:
    """``path`` referencing the hand articulation ``asset``, its colliders translucent (:data:`HAND_OPACITY`);
    returns the link prims in ``spec.link_names`` order (each with ``xformOp:translate`` / ``xformOp:orient``)."""
    from pxr import Gf, Usd, UsdGeom, Vt

    hand = UsdGeom.Xform.Define(stage, path)
    hand.GetPrim().GetReferences().AddReference(str(asset))
    links = [stage.GetPrimAtPath(f"{path}/links/{n}") for n in spec.link_names]
    missing = [n for n, p in zip(spec.link_names, links) if not p.IsValid()]
    if missing:
        raise DatasetError(f"{asset}: the hand asset has no link(s) {missing}; regenerate it with "
                           "`python tools/convert_usd.py`")
    for prim in Usd.PrimRange(hand.GetPrim()):
        if prim.IsA(UsdGeom.Gprim):
            gprim = UsdGeom.Gprim(prim)
            gprim.CreateDisplayColorPrimvar().Set(Vt.Vec3fArray([Gf.Vec3f(*HAND_COLOUR)]))
            gprim.CreateDisplayOpacityPrimvar().Set(Vt.FloatArray([HAND_OPACITY]))
    return links


def set_pose(ops: tuple, p, q_xyzw, time) -> None:
    """Time-sample ``(translate op, orient op)`` with position ``p`` [m] and quaternion ``q_xyzw``, normalised in
    float64 first: USD turns an orient into a rotation angle by ``2 acos(w)``, which a float32 quaternion's tiny norm
    error moves by up to 1e-3 rad when the angle is small."""
    from pxr import Gf

    q = np.asarray(q_xyzw, np.float64)
    q = q / np.linalg.norm(q)
    ops[0].Set(Gf.Vec3d(*map(float, p)), time)
    ops[1].Set(Gf.Quatd(float(q[3]), float(q[0]), float(q[1]), float(q[2])), time)


def write_grasp_stage(sel: GraspSelection, index: np.ndarray, target: Path, asset: Path):
    """Write the stage of the selected grasps ``index`` (positions in ``sel``, all of one object) to ``target``."""
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt

    g = {k: v[index] for k, v in sel.grasps.items()}
    obj = int(g["object_index"][0])
    stage, world = new_grasp_stage(target, len(index))
    world.SetCustomDataByKey("adfg:dataset", str(sel.path))
    world.SetCustomDataByKey("adfg:object", str(sel.objects["name"][obj]))

    store = GraspStore.open(sel.path)
    holder = UsdGeom.Xform.Define(stage, "/World/object")
    scale_op = holder.AddScaleOp(UsdGeom.XformOp.PrecisionDouble)
    define_object_mesh(stage, "/World/object/mesh", *store.object_mesh(obj))
    links = define_hand(stage, "/World/hand", asset, sel.spec)
    hp = stage.GetPrimAtPath("/World/hand")
    hp.CreateAttribute("adfg:jointNames", Sdf.ValueTypeNames.TokenArray).Set(sel.joint_names)
    joints_attr = hp.CreateAttribute("adfg:jointAngles", Sdf.ValueTypeNames.FloatArray)
    wrist_t = hp.CreateAttribute("adfg:wristTranslation", Sdf.ValueTypeNames.Float3)
    wrist_q = hp.CreateAttribute("adfg:wristOrient", Sdf.ValueTypeNames.Quatf)
    meta = UsdGeom.Scope.Define(stage, "/World/grasp").GetPrim()
    scalar = {k: meta.CreateAttribute(f"adfg:{k}", Sdf.ValueTypeNames.Float) for k in METRICS}
    flags = {k: meta.CreateAttribute(f"adfg:{name}", Sdf.ValueTypeNames.Bool) for k, name in
             (("accepted", "accepted"), ("validated", "validated"), ("valid_success", "success"),
              ("valid_func_success", "funcSuccess"))}
    row_attr = meta.CreateAttribute("adfg:row", Sdf.ValueTypeNames.Int)
    ops = [(p.GetAttribute("xformOp:translate"), p.GetAttribute("xformOp:orient")) for p in links]
    for frame, k in enumerate(index):
        t = Usd.TimeCode(frame)
        s = float(g["scale_factor"][frame])
        scale_op.Set(Gf.Vec3d(s, s, s), t)
        for l, link_ops in enumerate(ops):
            set_pose(link_ops, sel.link_pos[k, l], sel.link_quat[k, l], t)
        joints_attr.Set(Vt.FloatArray.FromNumpy(np.asarray(g["joint_angles"][frame], np.float32)), t)
        wrist_t.Set(Gf.Vec3f(*map(float, g["wrist_translation"][frame])), t)
        wq = g["wrist_quat"][frame]
        wrist_q.Set(Gf.Quatf(float(wq[3]), float(wq[0]), float(wq[1]), float(wq[2])), t)
        for key, attr in scalar.items():
            attr.Set(float(g[key][frame]), t)
        for key, attr in flags.items():
            attr.Set(bool(g[key][frame]), t)
        row_attr.Set(int(sel.rows[k]), t)
    validated = g["validated"].astype(bool)
    if validated.any():
        meta.CreateAttribute("adfg:SR", Sdf.ValueTypeNames.Float).Set(float(g["valid_success"][validated].mean()))
        meta.CreateAttribute("adfg:SR_func", Sdf.ValueTypeNames.Float).Set(
            float(g["valid_func_success"][validated].mean()))
    stage.GetRootLayer().Save()
    return stage


def export_usd(path: str | Path, out: str | Path, *, select: str | None = None, motion: dict | None = None) -> dict:
    """``dataset export --format usd``: one stage per object under ``out`` plus ``out/index.json`` (object → stage
    file, dataset rows per frame, and ``motion``'s entries when given: the recorded motion stage of ``--motion``);
    returns the summary the CLI prints."""
    sel = load_selection(path, select)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    asset = hand_asset(sel.spec, out)
    stages = {}
    for obj in np.unique(sel.grasps["object_index"]):
        index = np.flatnonzero(sel.grasps["object_index"] == obj)
        name = str(sel.objects["name"][obj])
        target = out / f"{stage_name(name)}.usda"
        write_grasp_stage(sel, index, target, asset)
        stages[name] = {"stage": target.name, "rows": [int(r) for r in sel.rows[index]]}
    summary = {"format": "usd", "out": str(out), "files": len(stages), "grasps": int(len(sel.rows)),
               "hand_asset": str(asset), "stages": stages, **(motion or {})}
    (out / "index.json").write_text(json.dumps(summary, indent=2))
    return summary


def view_selection(select: str | None, include_rejected: bool) -> str | None:
    """The ``--select`` the viewers use: ``select``, else every row with ``include_rejected`` (``None``: accepted)."""
    return "0:" if select is None and include_rejected else select


def export_view(path: str | Path, fmt: str, out: str | Path, *, select: str | None = None,
                include_rejected: bool = False, motion: dict | None = None) -> dict:
    """``dataset export --format usd|html``: the selected grasps (default: accepted, or every row with
    ``include_rejected``) as USD stages (:func:`export_usd`; ``motion``: entries for its index) or one HTML page
    (``grasp_view.export_html``)."""
    select = view_selection(select, include_rejected)
    if fmt == "usd":
        return export_usd(path, out, select=select, motion=motion)
    if fmt == "html":
        from adfg_warp.usd.grasp_view import export_html

        return export_html(path, out, select=select)
    raise DatasetError(f"--format {fmt!r}: the viewers are usd and html")
