"""CLI sub-command ``adfg-warp refine DATA.h5 --out REFINED.h5``: the settled grasps of a dataset, re-filtered."""

from __future__ import annotations

import argparse
from pathlib import Path


def _refine(args: argparse.Namespace) -> dict:
    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.refine.pipeline import RefineRequest, run_refine

    overrides = list(args.overrides)
    if args.collider is not None:  # as validate's flag: six_axis.collider, applied after --set
        overrides.append(f"six_axis.collider={args.collider}")
    six_axis = load_stage_config("validation", args.config, overrides)["six_axis"]
    req = RefineRequest(source=Path(args.file), out=Path(args.out), six_axis=six_axis,
                        device=resolve_device(args.device), rounds=args.rounds, joints=args.joints, seed=args.seed,
                        limit=args.limit, all_grasps=args.all, overwrite=args.overwrite,
                        progress=not (args.no_progress or args.json))
    summary = run_refine(req)
    if not args.json:
        print(f"{summary['out']}: {summary['grasps']} grasps refined ({summary['rounds']} round(s), joints "
              f"{summary['joints']}), {summary['accepted']} accepted; validate them with `adfg-warp validate "
              f"{summary['out']}`")
    return summary


def register(subparsers, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "refine", parents=[common], help="re-express a dataset's grasps where the test's closing leaves the object",
        description="Run the six-axis test's settle phase on a dataset's accepted grasps, re-express each settled "
                    "hand-object pose as a grasp (wrist in the object frame, settled joints), measure and filter it "
                    "with the synthesis code and write a new dataset (same schema; validate it as any other). "
                    "--config/--set change the validation config of the settle (six_axis.*); the filters are the "
                    "source dataset's.")
    p.add_argument("file", help="HDF5 dataset written by `adfg-warp synth` (or an earlier refine)")
    p.add_argument("--out", required=True, help="refined HDF5 dataset to write or resume")
    p.add_argument("--rounds", type=int, default=1, help="settle and re-express this many times (default: 1)")
    p.add_argument("--joints", default="settled", choices=("settled", "unpressed", "surface"),
                   help="joint angles of a refined grasp: where the fingers rested (default), those opened by the "
                        "squeeze's press, or opened and closed again to the object's surface")
    p.add_argument("--limit", type=int, default=None, help="refine only the first N accepted grasps")
    p.add_argument("--all", action="store_true", help="refine rejected grasps too (default: accepted only)")
    p.add_argument("--collider", default=None, metavar="mesh|sdf", help="contact model of the settle "
                   "(six_axis.collider); use the one the refined grasps will be validated with")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out instead of resuming")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (--json turns it off too)")
    p.set_defaults(handler=_refine)
