"""Opposition contact (issue 15): what opposes the functional finger in a grasp, and how far it is from the object.

Each GF option starts at what opposes the functional finger: on the root link (the palm: ``index``, ``middle``,
``thumb_palm`` on the built-in hands) it is a *power* grasp, whose palm should rest on the object; on another
finger's pad (``thumb_index``, ``thumb_middle``) a *pinch*, whose partner pad should touch it. A grasp's *patch* is
the hand's contact candidates on that start link (the 3 × 3 grid on the palm face; the two pad points of a
distal link); its gap is the patch's smallest signed distance to the object surface. The optimizer pulls the
patch onto the object with ``loss_options.opposition_palm_weight`` / ``opposition_pinch_weight`` (0 = off).

``python -m adfg_warp.synthesis.opposition FILE.h5 [--all]`` prints, per category and kind (power / pinch), the
patch gap [mm] of the accepted grasps of a synthesized file (exact SDF, BVH + winding number): median, p10 / p90,
how many touch (within 2 mm, the validation's contact gap) and how many are 3–10 mm off.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import warp as wp

from adfg_warp.hands.model import HandModel

TOUCH = 0.002
"""A gap at or below this [m] counts as touching (``six_axis.contact_gap``'s default, configs/validation.yaml)."""


def start_links(hand: HandModel, option: np.ndarray) -> np.ndarray:
    """Per grasp: the link its GF option starts on (the root link 0: a power grasp that closes onto the palm), [B]."""
    return hand.gf_start_link.numpy()[np.asarray(option, np.int64)]


def power_grasps(hand: HandModel, option: np.ndarray) -> np.ndarray:
    """Per grasp: whether its GF option starts on the root link (a power grasp), [B] bool."""
    return start_links(hand, option) == 0


def opposition_patches(ctx, option: np.ndarray | None) -> tuple[wp.array, wp.array] | None:
    """``(patch_link [B] int32, patch_weight [B] float)`` of a batch (:class:`~adfg_warp.energy.HandBatch`): each
    grasp's GF start link and the configured weight of its kind; ``None`` (the term off) when both weights are 0 or
    the GF options are unknown."""
    opt = ctx.loss.options
    if option is None or (opt.opposition_palm_weight == 0.0 and opt.opposition_pinch_weight == 0.0):
        return None
    link = start_links(ctx.hand, option).astype(np.int32)
    weight = np.where(link == 0, opt.opposition_palm_weight, opt.opposition_pinch_weight).astype(np.float32)
    return (wp.array(link, dtype=wp.int32, device=ctx.device), wp.array(weight, dtype=float, device=ctx.device))


def patch_gaps(hand: HandModel, objects, grasp_object: np.ndarray, q: np.ndarray, option: np.ndarray) -> np.ndarray:
    """Gap [m] of each grasp's patch: min exact SDF of the contact candidates on its GF start link in its object
    (``objects``: an ObjectModel on the hand's device), host [B]; NaN where that link has no contact candidate."""
    from adfg_warp.energy.queries import exact_object_sdf
    from adfg_warp.hands.fk import HandFK

    out = np.full(len(q), np.nan)
    if len(q) == 0:
        return out
    d = str(hand.prim_link.device)
    fk = HandFK(hand, len(q), requires_grad=False)
    fk.forward(wp.array(np.asarray(q, np.float32), dtype=float, device=d))
    points = fk.points("contact")[0]
    sdf = exact_object_sdf(objects, wp.array(np.asarray(grasp_object, np.int32), dtype=wp.int32, device=d), points)
    start = start_links(hand, option)
    on_patch = hand.contact_link.numpy()[None, :] == start[:, None]
    has = on_patch.any(axis=1)
    out[has] = np.where(on_patch, sdf, np.inf).min(axis=1)[has]
    return out


def _summary(gap_mm: np.ndarray) -> dict:
    gap_mm = gap_mm[np.isfinite(gap_mm)]
    if len(gap_mm) == 0:
        return {"grasps": 0}
    p10, p50, p90 = np.percentile(gap_mm, [10, 50, 90])
    return {"grasps": int(len(gap_mm)), "gap_mm_p50": round(float(p50), 2), "gap_mm_p10": round(float(p10), 2),
            "gap_mm_p90": round(float(p90), 2), "touching": int((gap_mm <= 1e3 * TOUCH).sum()),
            "within_3_10mm": int(((gap_mm >= 3.0) & (gap_mm <= 10.0)).sum())}


def file_patch_gaps(path: str, *, all_grasps: bool = False) -> list[dict]:
    """Per category (and ``all``) and kind (``power`` / ``pinch``): the patch-gap summary of the accepted
    (``all_grasps``: all) grasps of a synthesized file."""
    from adfg_warp.objects.model import ObjectModel
    from adfg_warp.validation.commands import load_validation_inputs

    inputs = load_validation_inputs(path, all_grasps=all_grasps, write=False)
    try:
        option = inputs.store.read_grasps(["init_option"])["init_option"][inputs.rows]
    finally:
        inputs.store.close()
    hand = HandModel.from_spec(inputs.spec, "cpu")
    objects = ObjectModel.build(inputs.assets, "cpu")
    gap = 1e3 * patch_gaps(hand, objects, inputs.grasp_object, inputs.q, option)
    kind = np.where(power_grasps(hand, option), "power", "pinch")
    category = np.array([inputs.assets[o].category for o in inputs.grasp_object])
    out = []
    for c in [*sorted(set(category)), "all"]:
        for k in ("power", "pinch"):
            sel = (kind == k) & ((category == c) | (c == "all"))
            out.append({"category": c, "kind": k, **_summary(gap[sel])})
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("file", help="a synthesized HDF5 grasp file")
    parser.add_argument("--all", action="store_true", help="all grasps, not only the accepted ones")
    args = parser.parse_args(argv)
    wp.config.quiet = True
    for line in file_patch_gaps(args.file, all_grasps=args.all):
        print(json.dumps(line))


if __name__ == "__main__":
    main()
