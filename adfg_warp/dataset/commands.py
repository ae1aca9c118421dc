"""CLI sub-commands ``adfg-warp dataset stats|report|export|import|verify|repair``.

``verify`` exits 0 when every committed unit reads back as written (an unfinished run's journal may still hold
units to append: that is said, not counted as damage), 1 when something is damaged, 2 on bad input."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _stats(args: argparse.Namespace) -> dict:
    from adfg_warp.dataset.export import dataset_stats

    stats = dataset_stats(args.file)
    if not args.json:
        print(f"{stats['file']}: hand {stats['hand']}, {stats['objects']} objects, {stats['grasps']} grasps, "
              f"{stats['accepted']} accepted, {stats['validated']} validated"
              + (f", SR {stats['sr']:.1%}, SR_func {stats['sr_func']:.1%}" if stats["sr"] is not None else ""))
        basis = (f"of {stats['synthesized']} grasps synthesized" if stats["filter_basis"] == "synthesized"
                 else f"of the {stats['grasps']} stored rows (this file does not record what was synthesized)")
        print(f"filter pass rates ({basis}): " + ", ".join(
            f"{k} {v['pass_rate']:.1%}" for k, v in stats["filters"].items() if v["pass_rate"] is not None))
        print(f"{'hand/category/scale':40s} {'grasps':>7s} {'accepted':>9s} {'validated':>9s} {'held':>6s} "
              f"{'SR':>7s} {'SR_func':>7s}")
        for key, cell in stats["cells"].items():
            rates = "".join(f" {r:7.1%}" if r is not None else f" {'-':>7s}" for r in (cell["sr"], cell["sr_func"]))
            print(f"{key:40s} {cell['grasps']:7d} {cell['accepted']:9d} {cell['validated']:9d} {cell['success']:6d}"
                  + rates)
    return stats


def _report(args: argparse.Namespace) -> dict:
    from adfg_warp.dataset.report import dataset_report, report_lines

    report = dataset_report(args.file, per_scale=args.per_scale)
    if not args.json:
        print("\n".join(report_lines(report)))
    return report


def _store(path: str):
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.errors import DatasetError

    store = GraspStore(Path(path))
    if not store.path.exists() and not store.journal.exists():
        raise DatasetError(f"{path}: no such dataset")
    return store


def _finish(summary: dict, args: argparse.Namespace, code: int) -> dict:
    """Return the summary (exit 0), or print it and exit with ``code`` (the CLI prints JSON only on success)."""
    if code:
        if args.json:
            print(json.dumps(summary, sort_keys=True, default=str))
        sys.exit(code)
    return summary


def _verify(args: argparse.Namespace) -> dict:
    report = _store(args.file).verify()
    summary = report.summary()
    if not args.json:
        state = ("intact" if report.clean else "intact, unfinished" if report.intact else "DAMAGED")
        print(f"{args.file}: {state}: {len(report.units)} committed units checked"
              + ("" if report.checksums else " (structure only: no checksums)"))
        for line in report.lines():
            print(f"  {line}")
        if not report.intact:
            problem = report.unrepairable()
            print(f"  repair: {problem}" if problem else f"  repair: `adfg-warp dataset repair {args.file}` "
                  "rewrites it from the journal")
    return _finish(summary, args, 0 if report.intact else 1)


def _repair(args: argparse.Namespace) -> dict:
    store = _store(args.file)
    before = store.verify()
    problem = before.unrepairable()
    if problem:
        print(f"adfg-warp dataset repair: {args.file}: cannot be repaired: {problem}; nothing was changed",
              file=sys.stderr)
        return _finish({"file": args.file, "repaired": False, "problems": before.lines()}, args, 1)
    if before.clean:
        if not args.json:
            print(f"{args.file}: intact, nothing to repair")
        return {"file": args.file, "repaired": False, "problems": []}
    before, after = store.repair()
    summary = {"file": args.file, "repaired": True, "problems": before.lines(), "after": after.lines(),
               "rewritten_units": sorted(before.damaged), "appended_units": before.missing}
    if not args.json:
        print(f"{args.file}: repaired from the journal:")
        for line in before.lines():
            print(f"  was: {line}")
        print("  now: " + ("intact" if after.clean else "; ".join(after.lines())))
    return _finish(summary, args, 0 if after.clean else 1)


def _export(args: argparse.Namespace) -> dict:
    if args.format in ("usd", "html"):  # viewers of selected grasps (adfg_warp/usd/grasp_stage.py, grasp_view.py)
        from adfg_warp.errors import DatasetError
        from adfg_warp.usd.grasp_stage import export_view

        if args.hand is not None:
            raise DatasetError(f"--hand applies to --format dexgraspbench or dexgraspnet, not {args.format}")
        if args.motion and args.format != "usd":
            raise DatasetError(f"--motion applies to --format usd, not {args.format}")
        motion = None
        if args.motion:  # the six-axis test of the selected grasps, recorded first (adfg_warp/validation/record.py)
            from adfg_warp.validation.record import record_motion

            motion = record_motion(args.file, args.select, Path(args.out) / "motion.usda", device=args.device,
                                   include_rejected=args.include_rejected, config=args.config, overrides=args.overrides)
        summary = export_view(args.file, args.format, args.out, select=args.select,
                              include_rejected=args.include_rejected, motion=motion)
    else:  # other tools' formats (adfg_warp/interop/)
        from adfg_warp.errors import DatasetError
        from adfg_warp.interop import dexgraspbench, dexgraspnet

        if args.select is not None:
            raise DatasetError(f"--select applies to --format usd or html, not {args.format}")
        if args.motion:
            raise DatasetError(f"--motion applies to --format usd, not {args.format}")
        if args.format == "dexgraspbench":
            summary = dexgraspbench.export(args.file, args.out, accepted_only=not args.include_rejected,
                                           progress=not args.json, hand=args.hand, config=args.config,
                                           overrides=args.overrides)
        else:
            summary = dexgraspnet.export(args.file, args.out, accepted_only=not args.include_rejected, hand=args.hand)
    if not args.json:
        print(f"wrote {summary['grasps']} grasps in {summary['files']} files to {summary['out']}")
    return summary


def _import(args: argparse.Namespace) -> dict:
    from adfg_warp.interop.importer import import_dataset

    summary = import_dataset(args.dir, args.format, args.hand, args.out, overwrite=args.overwrite)
    if not args.json:
        print(f"imported {summary['grasps']} grasps on {summary['objects']} objects into {summary['out']} "
              f"(validate them with `adfg-warp validate {summary['out']}`)")
    return summary


def register(subparsers, common: argparse.ArgumentParser) -> None:
    parser = subparsers.add_parser("dataset", help="inspect and export grasp datasets")
    sub = parser.add_subparsers(dest="dataset_command", metavar="ACTION", required=True)
    p = sub.add_parser("stats", parents=[common], help="counts, filter pass rates, metric means, SR")
    p.add_argument("file", help="HDF5 dataset written by `adfg-warp synth`")
    p.set_defaults(handler=_stats)
    p = sub.add_parser("report", parents=[common], help="per category and scale bucket: accepted, failures per "
                       "filter, SR with and without the settle bound, SR_func, failed phases, settle motion")
    p.add_argument("file", help="HDF5 dataset written by `adfg-warp synth` (and validated)")
    p.add_argument("--per-scale", action="store_true", help="one row per scale index instead of per bucket of 5")
    p.set_defaults(handler=_report)
    p = sub.add_parser("export", parents=[common], help="write DexGraspNet or DexGraspBench files")
    p.add_argument("file", help="HDF5 dataset")
    p.add_argument("out", help="output directory")
    p.add_argument("--format", required=True, choices=["dexgraspnet", "dexgraspbench", "usd", "html"])
    p.add_argument("--include-rejected", action="store_true", help="export rejected grasps too")
    p.add_argument("--select", default=None, metavar="ROWS",
                   help="usd/html: grasp rows (0:10,42) and/or accepted, validated, success (default: accepted)")
    p.add_argument("--motion", action="store_true",
                   help="usd: also simulate the six-axis test of the selected grasps (one batch) and write their "
                        "motion to OUT/motion.usda (--config/--set: the validation config; the dataset is unchanged)")
    p.add_argument("--hand", default=None, metavar="HAND",
                   help="dexgraspbench/dexgraspnet: the hand YAML whose interop: section converts (default: the "
                        "packaged hand of the dataset's hand name)")
    p.set_defaults(handler=_export)
    p = sub.add_parser("import", parents=[common],
                       help="read DexGraspBench or DexGraspNet grasps into a dataset (validate, stats, viewers)")
    p.add_argument("dir", help="DexGraspBench grasp folder (searched recursively) or DexGraspNet result folder")
    p.add_argument("--format", required=True, choices=["dexgraspbench", "dexgraspnet"])
    p.add_argument("--hand", required=True, help="built-in hand or PATH.yaml (its interop: section maps the joints)")
    p.add_argument("--out", required=True, help="HDF5 dataset to write")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    p.set_defaults(handler=_import)
    p = sub.add_parser("verify", parents=[common],
                       help="check every unit's checksum (and its journal entry); exit 1 when damaged")
    p.add_argument("file", help="HDF5 dataset")
    p.set_defaults(handler=_verify)
    p = sub.add_parser("repair", parents=[common],
                       help="rewrite damaged or half-written units from the journal; says what cannot be repaired")
    p.add_argument("file", help="HDF5 dataset")
    p.set_defaults(handler=_repair)
