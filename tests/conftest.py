"""Shared pytest fixtures: every kernel test runs on the CPU and, when present, on cuda:0."""

from __future__ import annotations

import pytest
import warp as wp

wp.config.log_level = wp.LOG_WARNING
wp.init()

DEVICES = ["cpu"] + (["cuda:0"] if wp.get_cuda_device_count() > 0 else [])


@pytest.fixture(params=DEVICES)
def device(request) -> str:
    """A Warp device alias; CPU always, ``cuda:0`` when this machine has one."""
    return request.param
