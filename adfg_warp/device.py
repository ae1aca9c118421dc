"""Device selection shared by every stage: ``cuda:N`` when present, else ``cpu``; Warp initialisation."""

from __future__ import annotations

import os
import sys
import tempfile

import warp as wp

from adfg_warp.errors import ConfigError

NO_DRIVER_LINE = b"Warp CUDA warning: Could not find or load the NVIDIA CUDA driver"
"""Start of the line Warp's native library prints on every start of a machine without a CUDA driver (a CPU-only
machine is a supported setup: :func:`init_warp` keeps this one line off stderr)."""


def _warp_initialized() -> bool:
    from warp._src import context  # Warp keeps its runtime there once wp.init() has run

    return getattr(context, "runtime", None) is not None


def init_warp() -> None:
    """``wp.init()`` without the no-CUDA-driver line (:data:`NO_DRIVER_LINE`) on stderr.

    Warp 1.19 has no setting that skips the CUDA probe, and the line is written by native code straight to file
    descriptor 2, so during ``wp.init()`` that descriptor points at a temporary file; afterwards every other line
    (errors, other warnings) is written to the real stderr unchanged. Later calls return at once.
    """
    if _warp_initialized():
        return
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        try:
            wp.init()
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            held.seek(0)
            kept = [line for line in held.read().splitlines(keepends=True) if not line.startswith(NO_DRIVER_LINE)]
            if kept:
                os.write(2, b"".join(kept))


def default_device() -> str:
    """Return ``"cuda:0"`` when Warp sees a CUDA device, else ``"cpu"``."""
    init_warp()
    return "cuda:0" if wp.get_cuda_device_count() > 0 else "cpu"


def resolve_device(name: str | None) -> str:
    """Validate a device name (``cpu``, ``cuda``, ``cuda:N``) and return the canonical Warp alias."""
    init_warp()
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
            raise ConfigError(f"--device {name}: this machine has {count} CUDA device(s); use cpu"
                              + (f" or cuda:0..{count - 1}" if count else ""))
        return name
    raise ConfigError(f"--device {name!r}: expected cpu or cuda:N")


def torch_device(device: str) -> str:
    """The torch device string matching a Warp device alias (the aliases coincide: ``cpu``, ``cuda:N``; kept as the
    one place to change should they ever differ)."""
    return "cpu" if device == "cpu" else device
