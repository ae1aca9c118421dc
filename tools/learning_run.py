"""Train ScaleADFG-Net and evaluate it, sizes as arguments; prints one JSON line (for the GPU measurements).

    python tools/learning_run.py --train shadow_train.h5 --test shadow_test.h5 --out-dir runs/shadow \
        --steps 20000 --batch-size 256 --device cuda:0 --refine-steps 0,20 [--nproc 8] [--set model.latent=64 ...]

Steps: ``adfg-warp train`` (through ``torchrun --nproc_per_node N`` when ``--nproc`` > 1), then ``evaluate`` on the
test files' unseen objects once per ``--refine-steps`` value (with the six-axis test unless ``--no-validate``), then
the inference throughput: ``--throughput-grasps`` predictions (decoder + FK, no metrics) in batches of
``--throughput-batch``, after one warm-up pass. The JSON line holds the train summary, one evaluation per refine
value (overall + per category and scale) and the throughput.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path


def throughput(model: str, test: str, device: str, grasps: int, batch: int, include_seen: bool) -> dict:
    """Forward grasps/s of the network on ``device``: the object encoder once per target, then prior sample →
    decoder → FK hand points per grasp."""
    import numpy as np

    from adfg_warp.learning.checkpoint import load_checkpoint
    from adfg_warp.learning.evaluate import evaluation_targets
    from adfg_warp.learning.predict import Predictor

    ckpt = load_checkpoint(model)
    predictor = Predictor(ckpt, device)
    targets = evaluation_targets(test, ckpt, include_seen=include_seen)
    points, features = predictor.clouds(targets)
    per = max(1, grasps // len(targets))
    predictor.sample_q(points, features, per, seed=0, batch_size=batch)  # warm-up (allocations, kernels)
    q, seconds = predictor.sample_q(points, features, per, seed=1, batch_size=batch)
    return {"grasps": int(len(q)), "batch": batch, "seconds": round(seconds, 4), "targets": len(targets),
            "grasps_per_target": per,  # the object encoder runs once per target (Predictor.sample_q)
            "grasps_per_s": round(len(q) / seconds, 1), "finite": bool(np.isfinite(q).all())}


def run(args: argparse.Namespace) -> dict:
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model = str(out_dir / "model.pt")
    sets = [f"--set={s}" for s in args.set]
    train_cmd = ["train", *args.train, "--out", model, "--steps", str(args.steps), "--batch-size",
                 str(args.batch_size), "--device", args.device, "--seed", str(args.seed), "--json", *sets]
    if args.overwrite:
        train_cmd.append("--overwrite")
    t0 = time.perf_counter()
    if args.nproc > 1:
        cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={args.nproc}",
               "-m", "adfg_warp.cli", *train_cmd]
    else:
        cmd = [sys.executable, "-m", "adfg_warp.cli", *train_cmd]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        raise SystemExit(f"train failed (exit {done.returncode})")
    train_summary = json.loads(done.stdout.strip().splitlines()[-1])
    train_summary["wall_s_with_startup"] = round(time.perf_counter() - t0, 3)
    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.learning.evaluate import evaluate

    device = resolve_device(args.device)
    six_axis = None if args.no_validate else load_stage_config("validation", None, args.validation_set)["six_axis"]
    evals = {}
    for refine in [int(v) for v in args.refine_steps.split(",")]:
        t1 = time.perf_counter()
        s = evaluate(model, args.test, grasps=args.grasps, seed=args.seed, refine_steps=refine, device=device,
                     include_seen=args.include_seen, six_axis=six_axis, progress=False,
                     scales=[float(v) for v in args.scale.split(",")] if args.scale else None)
        s["wall_s"] = round(time.perf_counter() - t1, 3)
        evals[str(refine)] = s
    result = {"model": model, "train": train_summary, "evaluate": evals}
    if args.throughput_grasps > 0:
        result["throughput"] = throughput(model, args.test[0], device, args.throughput_grasps, args.throughput_batch,
                                          args.include_seen)
    return result


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--train", nargs="+", required=True, help="training datasets (one hand)")
    p.add_argument("--test", nargs="+", required=True, help="test datasets (their unseen objects are tested)")
    p.add_argument("--out-dir", required=True)
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--nproc", type=int, default=1, help="DDP processes (torchrun), one per GPU")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--grasps", type=int, default=16, help="predictions per test (object, scale)")
    p.add_argument("--refine-steps", default="0", help="comma list, e.g. 0,20: one evaluation each")
    p.add_argument("--scale", default=None, help="test at these (fractional) scale indices instead")
    p.add_argument("--include-seen", action="store_true")
    p.add_argument("--no-validate", action="store_true")
    p.add_argument("--validation-set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="learning config override")
    p.add_argument("--throughput-grasps", type=int, default=100_000)
    p.add_argument("--throughput-batch", type=int, default=10_000)
    p.add_argument("--overwrite", action="store_true", help="train from scratch even if model.pt exists")
    return p


def quiet_warp() -> None:
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING


if __name__ == "__main__":
    quiet_warp()
    print(json.dumps(run(parser().parse_args()), sort_keys=True, default=str))
