"""Fixtures of the learning tests: a tiny synthesized dataset and a small, briefly trained model (CPU)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from learning_cases import small_config

from adfg_warp.cli import main
from adfg_warp.learning.train import TrainRequest, train

torch.set_num_threads(1)  # the CPU test box is shared: one thread per process

@pytest.fixture(scope="package")
def tiny_data(tmp_path_factory) -> Path:
    """One drill at scales 0 and 7, 4 grasps each, rejected ones kept (8 grasps)."""
    out = tmp_path_factory.mktemp("learning") / "tiny.h5"
    rc = main(["synth", "--device", "cpu", "--category", "drill", "--objects", "1", "--scales", "15",
               "--scale-subset", "0,7", "--grasps", "4", "--keep-rejected", "--steps", "30", "--no-progress",
               "--out", str(out)])
    assert rc == 0
    return out


@pytest.fixture(scope="package")
def small_model(tiny_data, tmp_path_factory) -> Path:
    """A checkpoint of 20 training steps on the tiny dataset."""
    out = tmp_path_factory.mktemp("model") / "model.pt"
    train(TrainRequest(data=[str(tiny_data)], out=out, config=small_config("train.steps=20"), progress=False))
    return out
