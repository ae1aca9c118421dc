"""Training-step throughput of ScaleADFG-Net on a dataset file (synthesizes nothing); prints one JSON line.

    python tools/bench_train.py --data train.h5 --device cuda:0 --batch-size 256 --steps 200 [--warmup 20] \
        [--profile 10] [--set model.latent=64 ...]

Builds the training job exactly as ``adfg-warp train`` does (``learning.train.Trainer``: data on the device,
ground-truth hand points cached, the packaged learning config plus ``--set``), runs ``--warmup`` steps, then times
``--steps`` steps between two device synchronisations (no checkpoint, no log row, no validation inside the timed
loop). With ``--profile K``, K more steps run under ``torch.profiler`` and the top operators (by self device time on
CUDA, self CPU time on the CPU) go to stderr. With ``--breakdown R``, the parts of a step are timed one by one (R
repeats each, device-synchronised; :func:`breakdown`), beside the parts of the previous data path for comparison.
``--fk links`` swaps the network's hand FK (``TorchHandFK(batched=True)``, a few operators per level of the kinematic
tree) for the link-by-link arithmetic of before (~20 small operators per link) and recomputes the cached
ground-truth hand points with it, before the warm-up: the previous step, bit for bit (the same losses on the CPU),
on the same machine. ``--compile fk|model`` is an experiment ``adfg-warp train`` does not do: ``torch.compile`` of
the hand FK (``ScaleADFGNet.hand_points``) or of the whole network, before the warm-up (which then includes the
compile time). Nothing is written next to ``--data``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path


def sync(device: str) -> None:
    import torch

    if str(device).startswith("cuda"):
        torch.cuda.synchronize(device)


def bench(args: argparse.Namespace) -> dict:
    import torch

    from adfg_warp.config import load_stage_config
    from adfg_warp.learning.data import GraspRows
    from adfg_warp.learning.train import Trainer, TrainRequest

    if args.threads:
        torch.set_num_threads(args.threads)
    config = load_stage_config("learning", overrides=list(args.set))
    config["train"]["batch_size"] = args.batch_size
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        job = Trainer(TrainRequest(data=[args.data], out=Path(tmp) / "bench.pt", config=config, device=args.device,
                                   seed=args.seed, overwrite=True, progress=False))
        sync(job.device)
        setup_s = time.perf_counter() - t0
        if args.fk == "links":  # and the ground-truth hand points cached with it, as the set-up of before did
            job.net.fk = link_by_link_fk(job)
            job.trainset = GraspRows(job.data, job.train_rows, job.device, hand_points=job.net.hand_points)
            job.valset = GraspRows(job.data, job.val_rows, job.device, hand_points=job.net.hand_points)
        if args.compile == "fk":
            job.net.hand_points = torch.compile(job.net.hand_points)
        elif args.compile == "model":
            job.model = torch.compile(job.model)
        t_warm = time.perf_counter()
        for _ in range(args.warmup):
            terms = job.step()
        sync(job.device)
        t1 = time.perf_counter()
        warmup_s = t1 - t_warm
        for _ in range(args.steps):
            terms = job.step()
        sync(job.device)
        seconds = time.perf_counter() - t1
        totals = job.totals(terms)
        if args.profile:
            profile(job, args.profile)
        parts = breakdown(job, args.breakdown) if args.breakdown else None
    memory = torch.cuda.max_memory_allocated(job.device) if str(job.device).startswith("cuda") else None
    hand_cache = job.trainset.hand
    return {"data": args.data, "device": job.device, "batch_size": args.batch_size, "steps": args.steps,
            "warmup": args.warmup, "seconds": round(seconds, 4), "steps_per_s": round(args.steps / seconds, 2),
            "grasps_per_s": round(args.steps * args.batch_size / seconds, 1), "setup_s": round(setup_s, 3),
            "warmup_s": round(warmup_s, 3), "compile": args.compile, "fk": args.fk,
            "train_grasps": int(len(job.train_rows)), "last_chamfer": totals[1], "last_kld": totals[2],
            "hand_cache_bytes": hand_cache.numel() * hand_cache.element_size() if hand_cache is not None else 0,
            "hand_points": int(hand_cache.shape[1]) if hand_cache is not None else None,
            "max_memory_allocated_mib": round(memory / 2**20, 1) if memory is not None else None,
            "torch": torch.__version__, "threads": torch.get_num_threads(),
            "gpu": torch.cuda.get_device_name(job.device) if str(job.device).startswith("cuda") else None,
            "breakdown_ms": parts}


def link_by_link_fk(job):
    """The network's hand FK (same spec, point sample and dtype) with the link-by-link arithmetic, on its device."""
    import json

    import torch

    from adfg_warp.hands.model import build_host_arrays
    from adfg_warp.hands.spec import spec_from_dict
    from adfg_warp.hands.torch_fk import TorchHandFK

    spec = spec_from_dict(json.loads(job.data.hand_spec), source="bench_train")
    points = int(job.net.fk.surface_local.shape[0])
    host = build_host_arrays(spec, point_count=points, seed=job.req.seed)
    fk = TorchHandFK(host, dtype=job.net.fk.joint_pos.dtype, device=str(job.device))
    if not torch.equal(fk.surface_local, job.net.fk.surface_local):
        raise RuntimeError("link_by_link_fk: the rebuilt point sample differs from the network's")
    return fk


def breakdown(job, repeats: int) -> dict[str, float]:
    """Milliseconds per call of each part of a training step (mean of ``repeats`` after one untimed call; the device
    synchronised around each part), on one batch of step 0; also the whole step. ``previous:`` rows are the parts
    the device data path replaced: the per-item host batch with its copy, the FK of the ground truth per step, and
    the Chamfer through the full distance matrix (``torch.cdist`` and two minima, differentiated)."""
    import numpy as np
    import torch

    from adfg_warp.learning.data import GraspDataset
    from adfg_warp.learning.model import chamfer
    from adfg_warp.learning.train import step_batch, to_device

    net, device, seed = job.net, job.device, job.req.seed
    draw = lambda: step_batch(seed, 0, len(job.trainset), job.batch_size, net.latent)  # noqa: E731
    rows, eps = draw()
    positions = to_device(rows[job.local], device)
    b = job.trainset.batch(positions)
    z = to_device(eps[job.local], device)
    c = net.condition(b["points"], b["features"]).detach()
    hand = net.hand_points(net.decode(c, z)).detach().requires_grad_(True)
    items = GraspDataset(job.data, job.train_rows)
    links = job.net.fk if not job.net.fk.batched else link_by_link_fk(job)

    def links_fk():  # the decoder and the previous FK arithmetic
        pos, rot = links(net.decode(c, z))
        links.points("surface", pos, rot)[0].sum().backward()

    def full_matrix_chamfer():  # the Chamfer of before (affordance.geometry.chamfer squares in place: no backward)
        d = torch.cdist(hand, b["hand"]).square()
        (d.amin(dim=2).mean(dim=1) + d.amin(dim=1).mean(dim=1)).sum().backward()

    parts = {
        "draw positions + noise, copy to device": lambda: [to_device(x, device) for x in draw()],
        "gather batch on device (GraspRows.batch)": lambda: job.trainset.batch(positions),
        "object encoder fwd+bwd": lambda: net.condition(b["points"], b["features"]).sum().backward(),
        "hand encoder fwd+bwd": lambda: net.hand_encoder(b["hand"]).sum().backward(),
        "decoder + FK of predicted hand fwd+bwd": lambda: net.hand_points(net.decode(c, z)).sum().backward(),
        "Chamfer fwd+bwd": lambda: chamfer(hand, b["hand"]).sum().backward(),
        "Adam step": job.opt.step,
        "whole training step": job.step,
        "previous: host items + copy (GraspDataset.batch)":
            lambda: {k: v.to(device) for k, v in items.batch(np.asarray(rows[job.local])).items()},
        "previous: FK of ground-truth hand per step": lambda: torch.no_grad()(net.hand_points)(b["q"]),
        "previous: Chamfer via full distance matrix fwd+bwd": full_matrix_chamfer,
        "previous: decoder + link-by-link FK fwd+bwd": links_fk,
    }
    out = {}
    for name, fn in parts.items():
        fn()
        sync(device)
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        sync(device)
        out[name] = round((time.perf_counter() - t0) / repeats * 1e3, 3)
        print(f"{out[name]:10.3f} ms  {name}", file=sys.stderr)
    return out


def profile(job, steps: int) -> None:
    """``steps`` training steps under torch.profiler; the top-25 operator table goes to stderr."""
    from torch.profiler import ProfilerActivity
    from torch.profiler import profile as torch_profile

    cuda = str(job.device).startswith("cuda")
    activities = [ProfilerActivity.CPU, *([ProfilerActivity.CUDA] if cuda else [])]
    with torch_profile(activities=activities) as prof:
        for _ in range(steps):
            job.step()
        sync(job.device)
    key = "self_cuda_time_total" if cuda else "self_cpu_time_total"
    print(f"torch.profiler, {steps} steps:", file=sys.stderr)
    print(prof.key_averages().table(sort_by=key, row_limit=25), file=sys.stderr)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", required=True, help="a dataset written by `adfg-warp synth` (one hand)")
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--steps", type=int, default=200, help="timed steps")
    p.add_argument("--warmup", type=int, default=20, help="untimed steps first (allocator, kernels)")
    p.add_argument("--profile", type=int, default=0, metavar="K", help="K more steps under torch.profiler")
    p.add_argument("--breakdown", type=int, default=0, metavar="R", help="time each part of a step, R repeats")
    p.add_argument("--fk", choices=("batched", "links"), default="batched",
                   help="the network's FK arithmetic: batched (what train uses) or links (the previous one)")
    p.add_argument("--compile", choices=("none", "fk", "model"), default="none",
                   help="experiment: torch.compile the hand FK or the whole network first")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="learning config override")
    return p


if __name__ == "__main__":
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    print(json.dumps(bench(parser().parse_args()), sort_keys=True))
