"""CLI sub-commands ``adfg-warp dataset stats|export``."""

from __future__ import annotations

import argparse


def _stats(args: argparse.Namespace) -> dict:
    from adfg_warp.dataset.export import dataset_stats

    stats = dataset_stats(args.file)
    if not args.json:
        print(f"{stats['file']}: hand {stats['hand']}, {stats['objects']} objects, {stats['grasps']} grasps, "
              f"{stats['accepted']} accepted, {stats['validated']} validated"
              + (f", SR {stats['sr']:.1%}, SR_func {stats['sr_func']:.1%}" if stats["sr"] is not None else ""))
        print("filter pass rates: " + ", ".join(
            f"{k} {v['pass_rate']:.1%}" for k, v in stats["filters"].items() if v["pass_rate"] is not None))
        print(f"{'hand/category/scale':40s} {'grasps':>7s} {'accepted':>9s} {'validated':>9s} {'held':>6s}")
        for key, cell in stats["cells"].items():
            print(f"{key:40s} {cell['grasps']:7d} {cell['accepted']:9d} {cell['validated']:9d} {cell['success']:6d}")
    return stats


def _export(args: argparse.Namespace) -> dict:
    from adfg_warp.dataset.export import export_dataset

    summary = export_dataset(args.file, args.format, args.out, accepted_only=not args.include_rejected)
    if not args.json:
        print(f"wrote {summary['grasps']} grasps in {summary['files']} files to {summary['out']}")
    return summary


def register(subparsers, common: argparse.ArgumentParser) -> None:
    parser = subparsers.add_parser("dataset", help="inspect and export grasp datasets")
    sub = parser.add_subparsers(dest="dataset_command", metavar="ACTION", required=True)
    p = sub.add_parser("stats", parents=[common], help="counts, filter pass rates, metric means, SR")
    p.add_argument("file", help="HDF5 dataset written by `adfg-warp synth`")
    p.set_defaults(handler=_stats)
    p = sub.add_parser("export", parents=[common], help="write DexGraspNet or DexGraspBench files")
    p.add_argument("file", help="HDF5 dataset")
    p.add_argument("out", help="output directory")
    p.add_argument("--format", required=True, choices=["dexgraspnet", "dexgraspbench"])
    p.add_argument("--include-rejected", action="store_true", help="export rejected grasps too")
    p.set_defaults(handler=_export)
