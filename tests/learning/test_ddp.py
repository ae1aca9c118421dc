"""DDP: two CPU processes (gloo) give the loss and the weights of one process on the same global batch."""

from __future__ import annotations

import socket

import numpy as np
import torch
import torch.multiprocessing as mp
from learning_cases import ddp_worker, small_config

from adfg_warp.learning.checkpoint import load_checkpoint
from adfg_warp.learning.train import TrainRequest, train

STEPS = ["train.steps=3", "train.log_every=1"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_gloo_processes_match_one(tiny_data, tmp_path):
    one, two = tmp_path / "one.pt", tmp_path / "two.pt"
    summary = train(TrainRequest(data=[str(tiny_data)], out=one, config=small_config(*STEPS), progress=False))
    assert summary["world_size"] == 1
    mp.start_processes(ddp_worker, args=(2, _free_port(), str(tiny_data), str(two), STEPS), nprocs=2, join=True,
                       start_method="spawn")
    a, b = load_checkpoint(one), load_checkpoint(two)
    assert [r["step"] for r in a.log] == [r["step"] for r in b.log] == [1, 2, 3]
    for ra, rb in zip(a.log, b.log):  # the same global batch: the same loss (up to the order of the sums)
        for key in ("loss", "chamfer", "kld"):
            assert np.isclose(ra[key], rb[key], rtol=1e-5, atol=0), (key, ra[key], rb[key])
    for k in a.model:  # and, after three Adam steps on the averaged gradients, the same weights
        assert torch.allclose(a.model[k], b.model[k], rtol=1e-4, atol=1e-6), k
