"""Wall-clock time per named stage of a job, with the device synchronised at each stage boundary.

Warp launches are asynchronous on CUDA, so a plain ``perf_counter`` around a call measures only its host side;
:class:`StageTimes` synchronises the device before reading the clock, so the seconds it reports are the stage's
whole cost. Used by ``adfg-warp synth`` (``timings_s`` in its JSON summary) and by the benchmarks in ``tools/``.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

import warp as wp


class StageTimes:
    """Accumulates seconds per stage name over any number of ``with times.stage(name):`` blocks."""

    def __init__(self, device: str | None = None):
        self.device = device
        self.seconds: dict[str, float] = {}

    def _sync(self) -> None:
        if self.device is not None and wp.get_device(self.device).is_cuda:
            wp.synchronize_device(self.device)

    @contextmanager
    def stage(self, name: str):
        self._sync()
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self._sync()
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t0

    def add(self, seconds: dict[str, float]) -> None:
        """Add another run's ``seconds`` (e.g. a worker process's) stage by stage."""
        for name, value in seconds.items():
            self.seconds[name] = self.seconds.get(name, 0.0) + value

    def rounded(self, digits: int = 3) -> dict[str, float]:
        return {k: round(v, digits) for k, v in self.seconds.items()}


@contextmanager
def _no_stage(name: str):
    yield


def stage_of(times: StageTimes | None):
    """``times.stage``, or a context manager that does nothing when ``times`` is ``None``."""
    return times.stage if times is not None else _no_stage
