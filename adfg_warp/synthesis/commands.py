"""CLI sub-command ``adfg-warp synth``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from adfg_warp.config import config_arg, flag_arg


def _synth(args: argparse.Namespace) -> dict:
    from adfg_warp.device import resolve_device
    from adfg_warp.errors import ConfigError
    from adfg_warp.synthesis.pipeline import SynthRequest, load_synth_config, parse_categories, run_synth

    config = load_synth_config(args.config, args.overrides)  # checked against configs/schema.yaml
    if args.steps is not None:
        config["optimize"]["steps"] = args.steps  # checked while parsing (config_arg)
    if args.scale_subset is not None and any(not 0 <= s < args.scales for s in args.scale_subset):
        raise ConfigError(f"--scale-subset {','.join(map(str, args.scale_subset))}: indices must lie in "
                          f"0..{args.scales - 1} (--scales {args.scales})")
    req = SynthRequest(
        out=Path(args.out), config=config, device=resolve_device(args.device), seed=args.seed, hand=args.hand,
        categories=parse_categories(args.category), objects=args.objects, scales=args.scales,
        scale_subset=args.scale_subset, grasps=args.grasps, mesh_dir=Path(args.mesh_dir) if args.mesh_dir else None,
        keep_rejected=args.keep_rejected, overwrite=args.overwrite, progress=not (args.no_progress or args.json),
    )
    if args.ray is not None:  # the units on a Ray cluster; this process writes the dataset (docs/scale-out.md)
        from adfg_warp.scaleout.synth import run_synth_on_ray

        summary = run_synth_on_ray(req, args.ray)
    else:
        summary = run_synth(req)
    if args.preview and summary["dataset_grasps"] == 0:
        summary["preview"] = None  # an empty dataset is a result, not an error: say so and keep the exit code
        print(f"adfg-warp synth: no grasps in {summary['out']} (none accepted; --keep-rejected stores the rest), "
              "so no preview", file=sys.stderr)
    elif args.preview:
        from adfg_warp.synthesis.preview import render_preview

        summary["preview"] = render_preview(req.out, args.preview, device=req.device)
        from adfg_warp.usd.grasp_view import preview_html  # the same grasps, browsable: X.png's companion X.html

        summary["preview_html"] = preview_html(req.out, args.preview)
    if not args.json:
        print(f"{summary['out']}: {summary['grasps_run']} grasps synthesized, {summary['accepted']} accepted, "
              f"{summary['dataset_grasps']} in the dataset ({summary['grasps_per_s']} grasps/s)"
              + (f"; preview {summary['preview']}" if args.preview else "")
              + (f" and {summary['preview_html']}" if summary.get("preview_html") else ""))
    return summary


def _index_list(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(t) for t in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: must be comma-separated integers, e.g. 0,7,14") from None
    if any(v < 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text}: must be indices >= 0")
    return values


def register(subparsers, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser("synth", parents=[common], help="synthesize functional grasps into an HDF5 dataset",
                              description="Synthesize functional grasps (axis-alignment init, batched Warp "
                                          "optimization, filters) into a resumable HDF5 dataset.")
    p.add_argument("--hand", default="shadow", help="shadow, allegro, leap or PATH.yaml (default: shadow)")
    p.add_argument("--category", default="all", help="category, comma list, or 'all' (default: all five; with "
                                                        "--mesh-dir: the assets of these categories)")
    p.add_argument("--objects", type=flag_arg("synth", "objects"), default=1,
                   help="procedural objects per category (default: 1)")
    p.add_argument("--mesh-dir", default=None, help="use assets prepared by `adfg-warp assets ingest` instead (each "
                                                    "with the category it was ingested as)")
    p.add_argument("--scales", type=flag_arg("synth", "scales"), default=15,
                   help="scales in the category's size range (default: 15)")
    p.add_argument("--scale-subset", type=_index_list, default=None, metavar="I,J,...",
                   help="synthesize only these scale indices of the grid (default: all)")
    p.add_argument("--grasps", type=flag_arg("synth", "grasps"), default=2,
                   help="grasps per (object, scale) (default: 2, a CPU smoke test; use 16 or more for a dataset)")
    p.add_argument("--steps", type=config_arg("synth", "optimize.steps"), default=None,
                   help="optimization steps (default: config optimize.steps, 200)")
    p.add_argument("--out", default="grasps.h5", help="HDF5 dataset to write or resume (default: grasps.h5)")
    p.add_argument("--keep-rejected", action="store_true", help="store rejected grasps too")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset instead of resuming")
    p.add_argument("--preview", default=None, metavar="PNG",
                   help="render accepted grasps to this PNG (and a browser view beside it, .html)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars (--json turns them off too)")
    p.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="run the work units as tasks on a Ray cluster (one GPU or CPU each; ADDRESS as `ray start` "
                        "printed it, default: Ray's own lookup); this process writes --out (docs/scale-out.md)")
    p.set_defaults(handler=_synth)
