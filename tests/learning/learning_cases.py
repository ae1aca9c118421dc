"""Shared settings of the learning tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

from adfg_warp.config import load_stage_config

SMALL = ["data.accepted_only=false", "data.object_points=128", "data.hand_points=128",
         "model.point_widths=[32,64,128]", "model.decoder_widths=[128,128]", "model.latent=16",
         "train.batch_size=8", "train.checkpoint_every=10", "train.log_every=5"]
"""Config overrides of a small network (the tiny dataset's 8 grasps, all kept: none pass the filters at 30 steps)."""


def small_config(*extra: str) -> dict:
    return load_stage_config("learning", overrides=[*SMALL, *extra])


def ddp_worker(rank: int, world: int, port: int, data: str, out: str, extra: list[str]) -> None:
    """One process of a CPU DDP group (gloo) running ``train`` (module level, so ``spawn`` can pickle it)."""
    import os
    from pathlib import Path

    import torch

    from adfg_warp.learning.train import TrainRequest, train

    torch.set_num_threads(1)
    os.environ.update({"RANK": str(rank), "WORLD_SIZE": str(world), "LOCAL_RANK": str(rank),
                       "MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port)})
    try:
        train(TrainRequest(data=[data], out=Path(out), config=small_config(*extra), progress=False))
    finally:
        import torch.distributed as dist

        if dist.is_initialized():
            dist.destroy_process_group()
