"""CLI sub-commands ``adfg-warp execute`` (run trials on a driver, log to MCAP) and ``adfg-warp log summary``."""

from __future__ import annotations

import argparse
import json
import sys


def _execute(args: argparse.Namespace) -> dict:
    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.errors import ConfigError
    from adfg_warp.executor.run import execute

    cfg = load_stage_config("executor", args.config, args.overrides)
    if args.hold is not None:
        cfg["pipeline"]["hold_time"] = args.hold
    if args.object is not None and args.category is not None:
        raise ConfigError("give --object or --category, not both")
    if args.sweep:
        return _sweep(args, cfg, resolve_device(args.device))
    out = execute(driver=args.driver, grasps_from=args.grasps_from, log_path=args.log, trials=args.trials, cfg=cfg,
                  category=args.category, object_name=args.object, size=args.size, seed=args.seed,
                  device=resolve_device(args.device))
    if not args.json:
        print(f"{out['trials']} trial(s) on {out['object']}: SR {out['sr']}, SR_func {out['sr_func']}; "
              f"log {out['log']}", file=sys.stderr)
    return out


def _sweep(args: argparse.Namespace, cfg: dict, device: str) -> dict:
    from adfg_warp.errors import ConfigError
    from adfg_warp.executor.sweep import sweep
    from adfg_warp.objects.categories import CATEGORIES

    if args.driver != "sim" or args.object is not None or args.size is not None:
        raise ConfigError("--sweep runs the simulated robot on --category objects at their scales: leave out "
                          "--driver, --object and --size")
    cats = list(CATEGORIES) if args.category in (None, "all") else args.category.split(",")
    out = sweep(grasps_from=args.grasps_from, log_dir=args.log, trials=args.trials, cfg=cfg, categories=cats,
                objects=args.objects, scales=args.scales, object_seed=args.object_seed, seed=args.seed,
                device=device, progress=not (args.json or args.no_progress))
    if not args.json:
        for cat, st in out["per_category"].items():
            print(f"{cat}: {st['trials']} trials, SR {st['sr']:.2f}, SR_func {st['sr_func']:.2f}", file=sys.stderr)
        print(f"all: {out['trials']} trials, SR {out['sr']:.2f}, SR_func {out['sr_func']:.2f}; logs in {args.log}",
              file=sys.stderr)
    return out


def _summary(args: argparse.Namespace) -> dict:
    from adfg_warp.executor.mcap_log import summary

    out = summary(args.run)
    if not args.json:
        print(json.dumps(out, indent=2))
    return out


def register(subparsers, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser("execute", parents=[common], help="run grasp trials on a robot driver, log to MCAP",
                              description="Perceive → ICP → grasp candidate → +0.2 rad → grasp → lift → hold, on the "
                                          "simulated robot or a logged run; every run logged to MCAP (Foxglove).")
    p.add_argument("--driver", default="sim", help="sim (default) or replay:RUN.mcap")
    p.add_argument("--object", default=None, metavar="NAME|MESH",
                   help="the dataset's object of this name (DATA.h5) or a labelled mesh file (model.pt)")
    p.add_argument("--category", default=None,
                   help="the dataset's first object of this category (DATA.h5) or a procedural one (model.pt)")
    p.add_argument("--size", type=float, default=None, help="object size [m] (default: the dataset's median scale)")
    p.add_argument("--grasps-from", required=True, metavar="DATA.h5|model.pt", help="grasp candidates")
    p.add_argument("--trials", type=int, default=1, help="trials at random object poses (default 1)")
    p.add_argument("--hold", type=float, default=None, help="hold time [s] (default: config pipeline.hold_time)")
    p.add_argument("--log", default="run.mcap", help="MCAP run log to write (default run.mcap); with --sweep a "
                                                      "directory, one log per (object, scale)")
    p.add_argument("--sweep", action="store_true",
                   help="the measurement: --trials on each (object, scale) of --category (a comma list or all, the "
                        "default), SR / SR_func per category, latency; resumable (complete logs are read back)")
    p.add_argument("--objects", type=int, default=1,
                   help="--sweep: objects per category (dataset: its first; model: procedural seeds from "
                        "--object-seed) (default 1)")
    p.add_argument("--scales", type=int, default=3,
                   help="--sweep with a model: sizes spread over the category's scale grid (default 3; a dataset "
                        "runs every scale it stores)")
    p.add_argument("--object-seed", type=int, default=0,
                   help="--sweep with a model: first procedural object seed (past the training set's: held out)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (--json turns it off too)")
    p.set_defaults(handler=_execute)
    lg = subparsers.add_parser("log", help="inspect MCAP run logs")
    lsub = lg.add_subparsers(dest="log_command", metavar="SUBCOMMAND", required=True)
    s = lsub.add_parser("summary", parents=[common], help="channels, metadata and outcomes of a run log")
    s.add_argument("run", metavar="RUN.mcap")
    s.set_defaults(handler=_summary)
