"""Training of ScaleADFG-Net: seeded global batches, resumable checkpoints, DDP (torchrun), CSV log and loss PNG.

Every step's global batch (rows and posterior noise) is a pure function of ``(seed, step)``, so a run resumed from
its last checkpoint continues exactly where an uninterrupted one would be, and ``P`` DDP processes (each taking
rows ``rank::P`` of the global batch) compute the loss and gradient of the same global batch as one process does.
"""

from __future__ import annotations

import csv
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from adfg_warp.errors import ConfigError
from adfg_warp.hands.spec import spec_from_dict
from adfg_warp.learning.checkpoint import Checkpoint, CheckpointError, load_checkpoint
from adfg_warp.learning.data import GraspData, GraspDataset, feature_dim, select_rows, split_objects
from adfg_warp.learning.extra_losses import PartChamfer, Penetration
from adfg_warp.learning.model import ScaleADFGNet

LOG_COLUMNS = ("step", "loss", "chamfer", "kld", "penetration", "part_chamfer", "val_chamfer", "seconds")
"""Columns of the training log (``<out>.csv``; ``val_chamfer`` only on checkpoint steps, with z = μ)."""


@dataclass
class TrainRequest:
    """Everything ``adfg-warp train`` needs, after CLI parsing and config merging."""

    data: list[str]
    out: Path
    config: dict
    device: str = "cpu"
    seed: int = 0
    overwrite: bool = False
    progress: bool = True


def step_batch(seed: int, step: int, row_count: int, batch_size: int, latent: int
               ) -> tuple[np.ndarray, torch.Tensor]:
    """The global batch of a step: positions into the training rows ``[B]`` and posterior noise ``[B, N_z]``."""
    rng = np.random.default_rng([int(seed), int(step)])
    rows = rng.choice(row_count, size=batch_size, replace=row_count < batch_size)
    gen = torch.Generator().manual_seed(int(rng.integers(2**62)))
    return rows, torch.randn(batch_size, latent, generator=gen)


class _Dist:
    """This process's place in a torchrun group (rank 0 of 1 without torchrun)."""

    def __init__(self, device: str):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.device = device
        if self.world > 1:
            import torch.distributed as dist

            if device != "cpu":
                self.device = f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}"
                torch.cuda.set_device(self.device)
            if not dist.is_initialized():
                dist.init_process_group(backend="gloo" if device == "cpu" else "nccl")

    def sum(self, values: torch.Tensor) -> torch.Tensor:
        if self.world > 1:
            import torch.distributed as dist

            values = values.clone()
            dist.all_reduce(values)
        return values


def _resumable(config: dict) -> dict:
    """The config without ``train.steps`` (a run may be resumed with more steps)."""
    return {**config, "train": {k: v for k, v in config["train"].items() if k != "steps"}}


def _resume(req: TrainRequest, data: GraspData) -> Checkpoint | None:
    if not req.out.exists() or req.overwrite:
        return None
    ckpt = load_checkpoint(req.out)
    if _resumable(ckpt.config) != _resumable(req.config) or ckpt.seed != req.seed or ckpt.datasets != data.hashes:
        raise CheckpointError(f"{req.out}: was trained with another config, seed or data (only train.steps may "
                              "change on resume); use another --out, or --overwrite to start over")
    ckpt.check_hand(data.hand, data.hand_spec, where=f"{', '.join(req.data)}")
    ckpt.config = req.config
    return ckpt


def train(req: TrainRequest) -> dict:
    """Run (or resume) a training job; returns the JSON summary (on every rank; only rank 0 writes files)."""
    t_start = time.perf_counter()
    cfg, tc = req.config, req.config["train"]
    dist = _Dist(req.device)
    device = dist.device
    data = GraspData(req.data, cfg["data"], seed=req.seed)
    split = split_objects(list(data.object_name), val_fraction=float(cfg["data"]["val_fraction"]),
                          test_fraction=float(cfg["data"]["test_fraction"]), seed=req.seed)
    dc = cfg["data"]
    train_rows = select_rows(data.rows_of(split["train"]), data.category, data.scale_index,
                             scales=[int(v) for v in dc["scales"]], per_category=int(dc["grasps_per_category"]),
                             seed=req.seed)
    val_rows = data.rows_of(split["val"])
    if not len(train_rows):
        raise ConfigError(f"no training grasps left after the split and data.scales {dc['scales']} (objects: "
                          f"{len(split['train'])} train); check the datasets' scales")
    trainset, valset = GraspDataset(data, train_rows), GraspDataset(data, val_rows)
    spec = spec_from_dict(json.loads(data.hand_spec), source=f"{req.data[0]}:/hand_spec")
    torch.manual_seed(req.seed)
    net = ScaleADFGNet(spec, cfg["model"], feature_dim=feature_dim(cfg["data"]["features"]),
                       hand_points=int(cfg["data"]["hand_points"]), seed=req.seed)
    opt = torch.optim.Adam(net.parameters(), lr=float(tc["lr"]), weight_decay=float(tc["weight_decay"]))
    if cfg["model"]["init_from_data"]:
        net.init_output_bias(torch.as_tensor(data.q[train_rows]))
    ckpt = _resume(req, data)
    step, log = 0, []
    if ckpt is not None:
        net.load_state_dict(ckpt.model)
        opt.load_state_dict(ckpt.optimizer)
        step, log = int(ckpt.step), list(ckpt.log)
    net.to(device)
    for state in opt.state.values():
        for k, v in state.items():
            if torch.is_tensor(v) and k != "step":
                state[k] = v.to(device)
    model = net
    if dist.world > 1:
        from torch.nn.parallel import DistributedDataParallel

        model = DistributedDataParallel(net, device_ids=None if device == "cpu" else [device])
    steps, batch_size = int(tc["steps"]), int(tc["batch_size"])
    if batch_size < dist.world:
        raise ConfigError(f"train.batch_size {batch_size}: smaller than the {dist.world} DDP processes")
    penetration = Penetration(data, train_rows, device) if float(tc["penetration_weight"]) > 0 else None
    part_chamfer = None
    if float(tc["part_chamfer_weight"]) > 0:
        part_chamfer = PartChamfer(data, train_rows, device, spec, len(range(dist.rank, batch_size, dist.world)),
                                   hand_points=int(cfg["data"]["hand_points"]), seed=req.seed)

    def save() -> None:
        if dist.rank == 0:
            Checkpoint(hand=data.hand, hand_spec=data.hand_spec, config=cfg, feature_dim=net.feature_dim,
                       seed=req.seed, datasets=data.hashes, split=split,
                       model={k: v.detach().cpu().clone() for k, v in net.state_dict().items()},
                       optimizer=opt.state_dict(), step=step, log=log).save(req.out)
            write_log(req.out, log)

    bar = tqdm(total=steps, initial=min(step, steps), desc="train", unit="step",
               disable=not req.progress or dist.rank != 0, file=sys.stderr)
    t_loop = time.perf_counter()
    start_step = step
    while step < steps:
        rows, eps = step_batch(req.seed, step, len(trainset), batch_size, net.latent)
        local = np.arange(dist.rank, batch_size, dist.world)
        b = {k: v.to(device) for k, v in trainset.batch(rows[local]).items()}
        out = model(b["points"], b["features"], b["q"], eps[local].to(device))
        per_row = float(tc["chamfer_weight"]) * out["chamfer"] + float(tc["beta"]) * out["kld"]
        pen = penetration(b["index"], out["hand"]) if penetration is not None else torch.zeros_like(per_row)
        per_row = per_row + float(tc["penetration_weight"]) * pen
        part = part_chamfer(b["index"], out["q"]) if part_chamfer is not None else torch.zeros_like(per_row)
        per_row = per_row + float(tc["part_chamfer_weight"]) * part
        loss = per_row.sum() * (dist.world / batch_size)  # DDP averages over processes: the global batch mean
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        step += 1
        bar.update(1)
        sums = dist.sum(torch.stack([per_row.sum(), out["chamfer"].sum(), out["kld"].sum(), pen.sum(),
                                     part.sum()]).detach())
        totals = (sums / batch_size).cpu().tolist()
        checkpoint_now = step % int(tc["checkpoint_every"]) == 0 or step == steps
        if step % int(tc["log_every"]) == 0 or checkpoint_now or step == start_step + 1:
            row = dict(zip(LOG_COLUMNS, [step, *totals, None, round(time.perf_counter() - t_loop, 3)]))
            if checkpoint_now and len(valset):
                row["val_chamfer"] = reconstruction_chamfer(net, valset, device)
            log.append(row)
            bar.set_postfix(chamfer=f"{totals[1]:.3g}", kld=f"{totals[2]:.3g}")
        if checkpoint_now:
            save()
    bar.close()
    if step == start_step and dist.rank == 0 and (req.overwrite or not req.out.exists()):
        save()
    last = log[-1] if log else {}
    return {"out": str(req.out), "hand": data.hand, "device": device, "world_size": dist.world,
            "steps": step, "steps_run": step - start_step, "resumed": ckpt is not None,
            "train_grasps": int(len(train_rows)), "val_grasps": int(len(val_rows)),
            "objects": {k: len(v) for k, v in split.items()}, "loss": last.get("loss"),
            "chamfer": last.get("chamfer"), "kld": last.get("kld"), "val_chamfer": last.get("val_chamfer"),
            "wall_s": round(time.perf_counter() - t_start, 3),
            "steps_per_s": round((step - start_step) / (time.perf_counter() - t_loop), 3) if step > start_step
            else None}


@torch.no_grad()
def reconstruction_chamfer(net: ScaleADFGNet, dataset: GraspDataset, device: str, *, batch: int = 256) -> float:
    """Mean squared Chamfer [m²] of the reconstructions (posterior mean z = μ) of every item of ``dataset``."""
    total = 0.0
    for start in range(0, len(dataset), batch):
        b = {k: v.to(device) for k, v in dataset.batch(np.arange(start, min(start + batch, len(dataset)))).items()}
        eps = torch.zeros(len(b["q"]), net.latent, device=device)
        total += float(net(b["points"], b["features"], b["q"], eps)["chamfer"].sum())
    return total / max(len(dataset), 1)


def write_log(out: Path, log: list[dict]) -> None:
    """``<out>.csv`` and ``<out>.log.json`` (one row per logged step) and ``<out>.png`` (loss curves), beside the
    checkpoint."""
    out = Path(out)
    out.with_suffix(".log.json").write_text(json.dumps(log))
    with open(out.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=LOG_COLUMNS)
        w.writeheader()
        for row in log:
            w.writerow({k: row.get(k) for k in LOG_COLUMNS})
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    steps = [r["step"] for r in log]
    axes[0].semilogy(steps, [r["chamfer"] for r in log], label="train Chamfer [m²]")
    val = [(r["step"], r["val_chamfer"]) for r in log if r.get("val_chamfer") is not None]
    if val:
        axes[0].semilogy(*zip(*val), "o-", label="val Chamfer (z = μ)")
    axes[1].plot(steps, [r["kld"] for r in log], label="KLD")
    for ax in axes:
        ax.set_xlabel("step")
        ax.legend()
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"), dpi=90)
    plt.close(fig)
