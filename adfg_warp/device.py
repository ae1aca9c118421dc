"""Device selection shared by every stage: ``cuda:N`` when present, else ``cpu``."""

from __future__ import annotations

import warp as wp

from adfg_warp.errors import ConfigError


def default_device() -> str:
    """Return ``"cuda:0"`` when Warp sees a CUDA device, else ``"cpu"``."""
    wp.init()
    return "cuda:0" if wp.get_cuda_device_count() > 0 else "cpu"


def resolve_device(name: str | None) -> str:
    """Validate a device name (``cpu``, ``cuda``, ``cuda:N``) and return the canonical Warp alias."""
    wp.init()
    if name is None or name == "":
        return default_device()
    if name == "cpu":
        return "cpu"
    if name == "cuda":
        name = "cuda:0"
    if name.startswith("cuda:"):
        try:
            index = int(name.split(":", 1)[1])
        except ValueError:
            raise ConfigError(f"--device {name!r}: expected cpu or cuda:N with an integer N") from None
        count = wp.get_cuda_device_count()
        if index >= count:
            raise ConfigError(f"--device {name}: this machine has {count} CUDA device(s); use cpu or cuda:0..{count - 1}")
        return name
    raise ConfigError(f"--device {name!r}: expected cpu or cuda:N")


def torch_device(device: str) -> str:
    """The torch device string matching a Warp device alias."""
    return "cpu" if device == "cpu" else device
