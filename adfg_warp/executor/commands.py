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
    out = execute(driver=args.driver, grasps_from=args.grasps_from, log_path=args.log, trials=args.trials, cfg=cfg,
                  category=args.category, object_name=args.object, size=args.size, seed=args.seed,
                  device=resolve_device(args.device))
    if not args.json:
        print(f"{out['trials']} trial(s) on {out['object']}: SR {out['sr']}, SR_func {out['sr_func']}; "
              f"log {out['log']}", file=sys.stderr)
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
    p.add_argument("--log", default="run.mcap", help="MCAP run log to write (default run.mcap)")
    p.set_defaults(handler=_execute)
    lg = subparsers.add_parser("log", help="inspect MCAP run logs")
    lsub = lg.add_subparsers(dest="log_command", metavar="SUBCOMMAND", required=True)
    s = lsub.add_parser("summary", parents=[common], help="channels, metadata and outcomes of a run log")
    s.add_argument("run", metavar="RUN.mcap")
    s.set_defaults(handler=_summary)
