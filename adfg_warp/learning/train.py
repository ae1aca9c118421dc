"""Training of ScaleADFG-Net: seeded global batches, resumable checkpoints, DDP (torchrun), CSV log and loss PNG.

The data a step needs lives on the training device (:class:`~adfg_warp.learning.data.GraspRows`: object clouds,
per-row cloud / scale / ``q`` and the ground-truth hand points, computed once), so a step is a host-side draw of
``B`` positions and noise (copied without waiting), gathers, the network and the loss; the host reads values back
only on log steps.

Every step's global batch (rows and posterior noise) is a pure function of ``(seed, step)``, so a run resumed from
its last checkpoint continues where an uninterrupted one would be (bit for bit on the CPU; on CUDA the backward of
the Chamfer's ``gather`` adds in an unspecified order, so a resumed GPU run agrees to rounding), and ``P`` DDP
processes (each taking rows ``rank::P`` of the global batch) compute the loss and gradient of the same global batch
as one process does.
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
from adfg_warp.learning.data import GraspData, GraspRows, feature_dim, select_rows, split_objects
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


def to_device(x: np.ndarray | torch.Tensor, device: str) -> torch.Tensor:
    """A host array on ``device`` without waiting for the device: through pinned memory, non-blocking, on CUDA."""
    t = torch.as_tensor(x)
    return t.pin_memory().to(device, non_blocking=True) if str(device).startswith("cuda") else t


class Trainer:
    """One training job's state, built once: data on the device (:class:`GraspRows`, ground-truth hand points
    cached), split, network, optimizer, the optional Warp terms and the checkpoint to resume from.

    :meth:`step` is a training step with no host round trip (the global batch's positions and noise are drawn on the
    host by :func:`step_batch` and copied asynchronously); :meth:`totals` reads a step's loss terms back (the log
    steps only)."""

    def __init__(self, req: TrainRequest):
        cfg, tc, dc = req.config, req.config["train"], req.config["data"]
        self.req, self.tc = req, tc
        self.dist = _Dist(req.device)
        device = self.device = self.dist.device
        data = self.data = GraspData(req.data, dc, seed=req.seed)
        self.split = split_objects(list(data.object_name), val_fraction=float(dc["val_fraction"]),
                                   test_fraction=float(dc["test_fraction"]), seed=req.seed)
        self.train_rows = select_rows(data.rows_of(self.split["train"]), data.category, data.scale_index,
                                      scales=[int(v) for v in dc["scales"]],
                                      per_category=int(dc["grasps_per_category"]), seed=req.seed)
        self.val_rows = data.rows_of(self.split["val"])
        if not len(self.train_rows):
            raise ConfigError(f"no training grasps left after the split and data.scales {dc['scales']} (objects: "
                              f"{len(self.split['train'])} train); check the datasets' scales")
        spec = spec_from_dict(json.loads(data.hand_spec), source=f"{req.data[0]}:/hand_spec")
        torch.manual_seed(req.seed)
        net = self.net = ScaleADFGNet(spec, cfg["model"], feature_dim=feature_dim(dc["features"]),
                                      hand_points=int(dc["hand_points"]), seed=req.seed)
        self.opt = torch.optim.Adam(net.parameters(), lr=float(tc["lr"]), weight_decay=float(tc["weight_decay"]))
        if cfg["model"]["init_from_data"]:
            net.init_output_bias(torch.as_tensor(data.q[self.train_rows]))
        self.ckpt = _resume(req, data)
        self.step_count, self.log = 0, []
        if self.ckpt is not None:
            net.load_state_dict(self.ckpt.model)
            self.opt.load_state_dict(self.ckpt.optimizer)
            self.step_count, self.log = int(self.ckpt.step), list(self.ckpt.log)
        net.to(device)
        for state in self.opt.state.values():
            for k, v in state.items():
                if torch.is_tensor(v) and k != "step":
                    state[k] = v.to(device)
        self.model = net
        if self.dist.world > 1:
            from torch.nn.parallel import DistributedDataParallel

            self.model = DistributedDataParallel(net, device_ids=None if device == "cpu" else [device])
        self.batch_size = int(tc["batch_size"])
        if self.batch_size < self.dist.world:
            raise ConfigError(f"train.batch_size {self.batch_size}: smaller than the {self.dist.world} DDP processes")
        self.local = np.arange(self.dist.rank, self.batch_size, self.dist.world)
        """This process's positions in every global batch."""
        self.trainset = GraspRows(data, self.train_rows, device, hand_points=net.hand_points)
        self.valset = GraspRows(data, self.val_rows, device, hand_points=net.hand_points)
        self.weights = {k: float(tc[f"{k}_weight"]) for k in ("chamfer", "penetration", "part_chamfer")}
        self.penetration = Penetration(data, self.train_rows, device) if self.weights["penetration"] > 0 else None
        self.part_chamfer = None
        if self.weights["part_chamfer"] > 0:
            self.part_chamfer = PartChamfer(data, self.train_rows, device, spec, len(self.local),
                                            hand_points=int(dc["hand_points"]), seed=req.seed)

    def step(self) -> torch.Tensor:
        """One optimizer step on the global batch of step :attr:`step_count` (then advanced); returns this process's
        per-row terms ``[5, B_local]`` (loss, chamfer, kld, penetration, part_chamfer), still on the device."""
        rows, eps = step_batch(self.req.seed, self.step_count, len(self.trainset), self.batch_size, self.net.latent)
        positions = rows[self.local]
        b = self.trainset.batch(to_device(positions, self.device))
        out = self.model(b["points"], b["features"], b["q"], to_device(eps[self.local], self.device), b["hand"])
        w = self.weights
        per_row = w["chamfer"] * out["chamfer"] + float(self.tc["beta"]) * out["kld"]
        data_rows = self.train_rows[positions]
        pen = (self.penetration(data_rows, out["hand"]) if self.penetration is not None
               else torch.zeros_like(per_row))
        part = (self.part_chamfer(data_rows, out["q"]) if self.part_chamfer is not None
                else torch.zeros_like(per_row))
        per_row = per_row + w["penetration"] * pen + w["part_chamfer"] * part
        loss = per_row.sum() * (self.dist.world / self.batch_size)  # DDP averages over processes: the batch mean
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        self.step_count += 1
        return torch.stack([per_row, out["chamfer"], out["kld"], pen, part]).detach()

    def totals(self, terms: torch.Tensor) -> list[float]:
        """The global batch means of a step's terms (summed over the DDP processes; one device → host read)."""
        return (self.dist.sum(terms.sum(dim=1)) / self.batch_size).cpu().tolist()

    def save(self) -> None:
        """The checkpoint and the log files (rank 0 only)."""
        if self.dist.rank == 0:
            net, data = self.net, self.data
            Checkpoint(hand=data.hand, hand_spec=data.hand_spec, config=self.req.config, feature_dim=net.feature_dim,
                       seed=self.req.seed, datasets=data.hashes, split=self.split,
                       model={k: v.detach().cpu().clone() for k, v in net.state_dict().items()},
                       optimizer=self.opt.state_dict(), step=self.step_count, log=self.log).save(self.req.out)
            write_log(self.req.out, self.log)


def train(req: TrainRequest) -> dict:
    """Run (or resume) a training job; returns the JSON summary (on every rank; only rank 0 writes files)."""
    t_start = time.perf_counter()
    job = Trainer(req)
    tc, dist, net = job.tc, job.dist, job.net
    steps = int(tc["steps"])
    bar = tqdm(total=steps, initial=min(job.step_count, steps), desc="train", unit="step",
               disable=not req.progress or dist.rank != 0, file=sys.stderr)
    t_loop = time.perf_counter()
    start_step = job.step_count
    while job.step_count < steps:
        terms = job.step()
        step = job.step_count
        bar.update(1)
        checkpoint_now = step % int(tc["checkpoint_every"]) == 0 or step == steps
        if step % int(tc["log_every"]) == 0 or checkpoint_now or step == start_step + 1:
            totals = job.totals(terms)
            row = dict(zip(LOG_COLUMNS, [step, *totals, None, round(time.perf_counter() - t_loop, 3)]))
            if checkpoint_now and len(job.valset):
                row["val_chamfer"] = reconstruction_chamfer(net, job.valset)
            job.log.append(row)
            bar.set_postfix(chamfer=f"{totals[1]:.3g}", kld=f"{totals[2]:.3g}")
        if checkpoint_now:
            job.save()
    bar.close()
    step = job.step_count
    if step == start_step and dist.rank == 0 and (req.overwrite or not req.out.exists()):
        job.save()
    last = job.log[-1] if job.log else {}
    return {"out": str(req.out), "hand": job.data.hand, "device": job.device, "world_size": dist.world,
            "steps": step, "steps_run": step - start_step, "resumed": job.ckpt is not None,
            "train_grasps": int(len(job.train_rows)), "val_grasps": int(len(job.val_rows)),
            "objects": {k: len(v) for k, v in job.split.items()}, "loss": last.get("loss"),
            "chamfer": last.get("chamfer"), "kld": last.get("kld"), "val_chamfer": last.get("val_chamfer"),
            "wall_s": round(time.perf_counter() - t_start, 3), "setup_s": round(t_loop - t_start, 3),
            "steps_per_s": round((step - start_step) / (time.perf_counter() - t_loop), 3) if step > start_step
            else None}


@torch.no_grad()
def reconstruction_chamfer(net: ScaleADFGNet, rows: GraspRows, *, batch: int = 256) -> float:
    """Mean squared Chamfer [m²] of the reconstructions (posterior mean z = μ) of every row of ``rows``."""
    total = 0.0
    for start in range(0, len(rows), batch):
        b = rows.batch(torch.arange(start, min(start + batch, len(rows)), device=rows.device))
        eps = torch.zeros(len(b["q"]), net.latent, device=rows.device)
        total += float(net(b["points"], b["features"], b["q"], eps, b.get("hand"))["chamfer"].sum())
    return total / max(len(rows), 1)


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
