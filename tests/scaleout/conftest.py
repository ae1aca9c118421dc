"""Shared fixtures of the scale-out tests: one local Ray cluster of 2 CPU workers per test session, and the small
synth command whose local run every Ray run is compared with."""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path

import h5py
import numpy as np
import pytest

from adfg_warp.cli import main
from adfg_warp.scaleout.ray_runner import CRASH_ENV

SYNTH = ["synth", "--device", "cpu", "--category", "spray_bottle,drill", "--objects", "1", "--scales", "15",
         "--scale-subset", "13,14", "--grasps", "4", "--steps", "20", "--seed", "7", "--keep-rejected",
         "--no-progress", "--set", "batch.unit_grasps_cpu=2", "--json"]
"""2 objects × 2 scales × 4 grasps = 16 grasps in 8 units of 2."""

UNSTABLE_ATTRS = {"created", "git_rev"}


def run_cli(capsys, args: list[str]) -> dict:
    """``adfg-warp ARGS`` in this process; its JSON summary (``--json`` must be in ``args``)."""
    capsys.readouterr()
    assert main(args) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def assert_same_dataset(a, b) -> None:
    """Every /grasps and /objects field and every stable root attribute of two datasets equal, bit for bit."""
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        for group in ("grasps", "objects"):
            assert sorted(fa[group]) == sorted(fb[group]), group
            for key in fa[group]:
                x, y = fa[group][key][()], fb[group][key][()]
                assert x.dtype == y.dtype and x.shape == y.shape, f"{group}/{key}"
                assert x.tobytes() == y.tobytes(), f"{group}/{key} differs"
        for key in set(fa.attrs) - UNSTABLE_ATTRS:
            assert np.array_equal(np.asarray(fa.attrs[key]), np.asarray(fb.attrs[key])), f"attribute {key}"


@pytest.fixture(scope="session")
def crash_marker(tmp_path_factory) -> Path:
    """While this file is absent, the first worker that finishes unit :data:`CRASH_UNIT` dies (``os._exit``) before
    returning it, and creates the file (so the retry, and every later run, goes through)."""
    marker = tmp_path_factory.mktemp("crash") / "crashed"
    marker.write_text("disarmed\n")
    return marker


CRASH_UNIT = 3


@pytest.fixture(scope="session")
def ray_address(crash_marker):
    """A local Ray cluster with 2 CPUs (so 2 CPU tasks at once), started once per session; its GCS address. Its
    workers carry the test-only :data:`CRASH_ENV` (armed by deleting :func:`crash_marker`)."""
    ray = pytest.importorskip("ray")
    os.environ[CRASH_ENV] = f"{CRASH_UNIT}:{crash_marker}"  # inherited by the cluster's processes only
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    finally:
        del os.environ[CRASH_ENV]
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


@pytest.fixture(scope="session")
def local_dataset(tmp_path_factory):
    """The :data:`SYNTH` dataset made by one local process (the reference of every Ray run)."""
    out = tmp_path_factory.mktemp("local") / "local.h5"
    with contextlib.redirect_stdout(io.StringIO()):  # its JSON line (capsys is per test)
        assert main([*SYNTH, "--out", str(out)]) == 0
    with h5py.File(out, "r") as f:
        assert f["grasps/q"].shape[0] == 16 and f.attrs["complete"]
    return out
