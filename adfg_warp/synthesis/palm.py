"""Power grasps and the palm (issue 15): which grasps close onto the palm, the palm patch, and how far the palm is
from the object at the grasp pose.

A *power grasp* is one whose GF option starts on the root link (the palm): ``index``, ``middle`` and
``thumb_palm`` on the built-in hands, not the pinch options that start on another finger's pad. The *palm patch* is
the hand's force-closure contact candidates on the root link (``HandGeometry.palm_index``: the 3 × 3 grid on the
palm face of the built-in and derived hands). The palm gap of a grasp is the smallest signed distance of its palm
patch to the object surface.

``python -m adfg_warp.synthesis.palm FILE.h5 [--all]`` prints, per category, the palm gap [mm] of the accepted power
grasps of a synthesized file (exact SDF, BVH + winding number): median, p10 / p90 and how many are within 2 mm (the
validation's contact gap) of the palm.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import warp as wp

from adfg_warp.hands.model import HandModel

PALM_TOUCH = 0.002
"""A palm gap at or below this [m] counts as touching (``six_axis.contact_gap``'s default, configs/validation.yaml)."""


def power_grasps(hand: HandModel, option: np.ndarray) -> np.ndarray:
    """Per grasp: whether its GF option starts on the root link (a power grasp that closes onto the palm), [B] bool."""
    return hand.gf_start_link.numpy()[np.asarray(option, np.int64)] == 0


def palm_gaps(hand: HandModel, objects, grasp_object: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Palm gap [m] of each grasp: min exact SDF of its palm patch in its object (``objects``: an ObjectModel on the
    hand's device), host [B]; NaN for a hand without palm contacts."""
    from adfg_warp.energy.geometry import HandGeometry
    from adfg_warp.energy.queries import exact_object_sdf
    from adfg_warp.hands.fk import HandFK

    d = str(hand.prim_link.device)
    palm = HandGeometry.from_hand_model(hand, d).palm_index
    if palm is None or len(q) == 0:
        return np.full(len(q), np.nan)
    palm = palm.numpy()
    fk = HandFK(hand, len(q), requires_grad=False)
    fk.forward(wp.array(np.asarray(q, np.float32), dtype=float, device=d))
    points = fk.points("contact")[0].numpy()[:, palm]
    sdf = exact_object_sdf(objects, wp.array(np.asarray(grasp_object, np.int32), dtype=wp.int32, device=d),
                           wp.array(points, dtype=wp.vec3, device=d))
    return sdf.min(axis=1)


def _summary(gap_mm: np.ndarray) -> dict:
    if len(gap_mm) == 0:
        return {"grasps": 0}
    p10, p50, p90 = np.percentile(gap_mm, [10, 50, 90])
    return {"grasps": int(len(gap_mm)), "gap_mm_p50": round(float(p50), 2), "gap_mm_p10": round(float(p10), 2),
            "gap_mm_p90": round(float(p90), 2), "touching": int((gap_mm <= 1e3 * PALM_TOUCH).sum()),
            "within_3_10mm": int(((gap_mm >= 3.0) & (gap_mm <= 10.0)).sum())}


def file_palm_gaps(path: str, *, all_grasps: bool = False) -> dict:
    """Per category (and ``all``): the palm-gap summary of the accepted (``all_grasps``: all) power grasps of a
    synthesized file."""
    from adfg_warp.hands.model import HandModel
    from adfg_warp.objects.model import ObjectModel
    from adfg_warp.validation.commands import load_validation_inputs

    inputs = load_validation_inputs(path, all_grasps=all_grasps, write=False)
    try:
        option = inputs.store.read_grasps(["init_option"])["init_option"][inputs.rows]
    finally:
        inputs.store.close()
    hand = HandModel.from_spec(inputs.spec, "cpu")
    power = power_grasps(hand, option)
    objects = ObjectModel.build(inputs.assets, "cpu")
    gap = 1e3 * palm_gaps(hand, objects, inputs.grasp_object[power], inputs.q[power])
    category = np.array([inputs.assets[o].category for o in inputs.grasp_object[power]])
    out = {c: _summary(gap[category == c]) for c in sorted(set(category))}
    out["all"] = _summary(gap)
    out["all"]["non_power"] = int((~power).sum())
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("file", help="a synthesized HDF5 grasp file")
    parser.add_argument("--all", action="store_true", help="all grasps, not only the accepted ones")
    args = parser.parse_args(argv)
    wp.config.quiet = True
    for key, value in file_palm_gaps(args.file, all_grasps=args.all).items():
        print(json.dumps({"category": key, **value}))


if __name__ == "__main__":
    main()
