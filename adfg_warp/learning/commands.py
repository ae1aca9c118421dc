"""CLI sub-commands ``adfg-warp train``, ``predict`` and ``evaluate`` (ScaleADFG-Net); one function each."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from adfg_warp.config import config_arg


def _config(args: argparse.Namespace) -> dict:
    from adfg_warp.config import load_stage_config

    return load_stage_config("learning", args.config, args.overrides)  # checked against configs/schema.yaml


def _threads(device: str) -> None:
    """On the CPU, torch's default thread pool oversubscribes a machine shared with Warp: keep it to the cores."""
    import os

    import torch

    if device == "cpu" and "OMP_NUM_THREADS" not in os.environ:
        torch.set_num_threads(max(1, min(torch.get_num_threads(), os.cpu_count() or 1)))


def train(args: argparse.Namespace) -> dict:
    from adfg_warp.device import resolve_device
    from adfg_warp.learning.train import TrainRequest, train

    config = _config(args)
    if args.steps is not None:
        config["train"]["steps"] = args.steps
    if args.batch_size is not None:
        config["train"]["batch_size"] = args.batch_size
    device = resolve_device(args.device)
    _threads(device)
    req = TrainRequest(data=list(args.data), out=Path(args.out), config=config, device=device, seed=args.seed,
                       overwrite=args.overwrite, progress=not (args.no_progress or args.json))
    summary = train(req)
    if not args.json and int(__import__("os").environ.get("RANK", "0")) == 0:
        print(f"{summary['out']}: {summary['steps']} steps ({summary['steps_run']} this run) on {summary['device']}"
              f" × {summary['world_size']}; Chamfer {summary['chamfer']}, val Chamfer {summary['val_chamfer']}")
    return summary


def _scales(text: str) -> list[float]:
    try:
        return [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: must be comma-separated scale indices, e.g. 0,7,14 or "
                                         "1.5") from None


def _mesh_targets(path: str, category: str | None, scales: list[float] | None, seed: int, device: str) -> list:
    import numpy as np

    from adfg_warp.errors import ConfigError
    from adfg_warp.learning.predict import Target, scale_size
    from adfg_warp.objects.asset import PartLabel
    from adfg_warp.objects.scales import SCALE_COUNT, scale_sizes
    from adfg_warp.objects.store import load_asset

    if category is None:
        raise ConfigError("--mesh needs --category (the object's category picks its scale range and labels)")
    asset = load_asset(path, category=category)
    if asset.face_labels is None or not np.any(asset.face_labels == PartLabel.FUNCTIONAL):
        from adfg_warp.affordance.transfer import CategoryLabeler
        from adfg_warp.device import torch_device

        asset = CategoryLabeler(category, seed=seed, device=torch_device(device)).label(asset)
    sizes = scale_sizes(category, SCALE_COUNT)
    targets = []
    for s in scales if scales is not None else range(SCALE_COUNT):
        size, index = scale_size(sizes, float(s))
        targets.append(Target(base=asset, size=size, scale_index=index, scale_sizes=sizes, extent=asset.extent,
                              scale=float(s)))
    return targets


def predict(args: argparse.Namespace) -> dict:
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.device import resolve_device
    from adfg_warp.errors import ConfigError
    from adfg_warp.learning.checkpoint import load_checkpoint
    from adfg_warp.learning.predict import Predictor, dataset_targets, write_predictions

    if (args.mesh is None) == (args.dataset is None):
        raise ConfigError("give exactly one of --mesh FILE and --dataset DATA.h5")
    device = resolve_device(args.device)
    _threads(device)
    ckpt = load_checkpoint(args.model)
    lc = ckpt.config["predict"]
    grasps = args.grasps if args.grasps is not None else int(lc["grasps"])
    refine = args.refine_steps if args.refine_steps is not None else int(lc["refine_steps"])
    if args.dataset is not None:
        attrs = GraspStore.open(args.dataset).attrs()
        ckpt.check_hand(attrs["hand"], attrs["hand_spec"], where=args.dataset)
        targets = dataset_targets(args.dataset, category=args.category, objects=args.object or None,
                                  scales=args.scale)
        if not targets:
            raise ConfigError(f"{args.dataset}: no objects match --category {args.category} / --object {args.object}")
    else:
        targets = _mesh_targets(args.mesh, args.category, args.scale, args.seed, device)
    predictor = Predictor(ckpt, device)
    with contextlib.redirect_stdout(sys.stderr):
        rec, seconds = predictor.records(targets, grasps, seed=args.seed, refine_steps=refine,
                                         batch_size=int(lc["batch_size"]))
    request = {"command": "predict", "mesh": args.mesh, "dataset": args.dataset, "category": args.category,
               "objects": args.object, "scales": args.scale, "grasps": grasps, "seed": args.seed,
               "refine_steps": refine}
    out = write_predictions(args.out, predictor, targets, rec, model_path=args.model, request=request,
                            overwrite=args.overwrite)
    n = len(rec["q"])
    summary = {"out": str(out), "model": args.model, "hand": ckpt.hand, "device": device, "targets": len(targets),
               "grasps": n, "accepted": int(rec["accepted"].sum()), "refine_steps": refine,
               "forward_s": round(seconds, 4), "grasps_per_s": round(n / seconds, 1) if seconds > 0 else None}
    if not args.json:
        print(f"{out}: {n} predicted grasps ({len(targets)} object scales), {summary['accepted']} pass the "
              f"synthesis filters; forward {summary['grasps_per_s']} grasps/s on {device}")
    return summary


def evaluate(args: argparse.Namespace) -> dict:
    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.learning.checkpoint import load_checkpoint
    from adfg_warp.learning.evaluate import evaluate

    device = resolve_device(args.device)
    _threads(device)
    lc = load_checkpoint(args.model).config["predict"]
    six_axis = None
    if not args.no_validate:
        six_axis = load_stage_config("validation", args.validation_config, args.validation_set)["six_axis"]
    with contextlib.redirect_stdout(sys.stderr):  # Newton prints on stdout; ours is the result line
        summary = evaluate(args.model, list(args.test), grasps=args.grasps or int(lc["grasps"]), seed=args.seed,
                           refine_steps=args.refine_steps if args.refine_steps is not None else int(lc["refine_steps"]),
                           device=device, include_seen=args.include_seen, six_axis=six_axis, out=args.out,
                           overwrite=args.overwrite, batch_size=int(lc["batch_size"]),
                           progress=not (args.no_progress or args.json), scales=args.scale)
    if not args.json:
        print(f"{'category':12s} {'scale':>5s} {'size_m':>7s} {'grasps':>6s} {'SR':>6s} {'SR_func':>7s} "
              f"{'d_G_cm':>7s} {'d_F_cm':>7s} {'d_IP_cm':>7s} {'d_SP_cm':>7s} {'div_rad':>7s}")
        for r in [*summary["table"], {"category": "all", "scale": float("nan"), "size_m": float("nan"),
                                      **summary["overall"]}]:
            def pct(v):
                return "   -" if v is None else f"{100 * v:5.1f}%"
            print(f"{r['category']:12s} {r['scale']:5g} {r['size_m']:7.3f} {r['grasps']:6d} {pct(r['sr']):>6s} "
                  f"{pct(r['sr_func']):>7s} {100 * r['d_g']:7.2f} {100 * r['d_f']:7.2f} {100 * r['d_ip']:7.2f} "
                  f"{100 * r['d_sp']:7.2f} {r['diversity_joint_rad']:7.3f}")
    return summary


def register(subparsers, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser("train", parents=[common], help="train ScaleADFG-Net (the CVAE) on grasp datasets",
                              description="Train ScaleADFG-Net on one hand's datasets (resumable; multi-GPU with "
                                          "torchrun --nproc_per_node N -m adfg_warp.cli train ...).")
    p.add_argument("data", nargs="+", help="HDF5 datasets written by `adfg-warp synth` (one hand)")
    p.add_argument("--out", default="model.pt", help="checkpoint to write or resume (default: model.pt; the log "
                                                     "goes to model.csv and model.png beside it)")
    p.add_argument("--steps", type=config_arg("learning", "train.steps"), default=None,
                   help="optimizer steps (default: config train.steps)")
    p.add_argument("--batch-size", type=config_arg("learning", "train.batch_size"), default=None,
                   help="global batch (default: config train.batch_size)")
    p.add_argument("--overwrite", action="store_true", help="start over instead of resuming from --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (--json turns it off too)")
    p.set_defaults(handler=train)

    p = subparsers.add_parser("predict", parents=[common], help="predict grasps with a trained model into a dataset",
                              description="Predict functional grasps with ScaleADFG-Net; writes the synth schema.")
    p.add_argument("model", help="checkpoint written by `adfg-warp train`")
    p.add_argument("--mesh", default=None, help="an asset (.ply from `adfg-warp assets ingest/generate`)")
    p.add_argument("--dataset", default=None, help="use the objects stored in this dataset")
    p.add_argument("--category", default=None, help="the mesh's category (with --dataset: only this category)")
    p.add_argument("--object", action="append", default=[], help="with --dataset: only this object (repeatable)")
    p.add_argument("--scale", type=_scales, default=None, metavar="S,...",
                   help="scale indices of the category's 15-scale grid; fractions interpolate (default: with --mesh "
                        "all 15, with --dataset the scales its grasps cover)")
    _inference_args(p)
    p.add_argument("--out", default="pred.h5", help="HDF5 dataset to write (default: pred.h5)")
    p.set_defaults(handler=predict)

    p = subparsers.add_parser("evaluate", parents=[common], help="SR, SR_func, d_G, d_F, d_IP, d_SP, diversity of "
                                                                  "a model on test datasets, per category and scale")
    p.add_argument("model", help="checkpoint written by `adfg-warp train`")
    p.add_argument("--test", nargs="+", required=True, help="HDF5 datasets whose objects and scales to test on")
    _inference_args(p)
    p.add_argument("--scale", type=_scales, default=None, metavar="S,...",
                   help="test at these (possibly fractional, i.e. unseen) scale indices of each test object's grid "
                        "(default: the scales the test file's grasps cover)")
    p.add_argument("--include-seen", action="store_true",
                   help="also test on objects of the model's training and validation split (default: unseen only)")
    p.add_argument("--no-validate", action="store_true", help="skip the six-axis test (no SR, SR_func)")
    p.add_argument("--validation-config", default=None, metavar="FILE.yaml", help="validation config layer")
    p.add_argument("--validation-set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a validation config value, e.g. six_axis.settle_time=0.05 (repeatable)")
    p.add_argument("--out", default=None, help="also write the predictions with their six-axis results here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (--json turns it off too)")
    p.set_defaults(handler=evaluate)


def _inference_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--grasps", type=config_arg("learning", "predict.grasps"), default=None,
                   help="grasps per (object, scale) (default: config predict.grasps)")
    p.add_argument("--refine-steps", type=config_arg("learning", "predict.refine_steps"), default=None,
                   help="synthesis-optimizer steps from each prediction (default: config predict.refine_steps, 0)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output file")
