"""Crash safety: `adfg-warp synth` killed with SIGKILL mid-run and restarted loses and duplicates no grasp."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np

from adfg_warp.dataset.store import GraspStore


def _command(out) -> list[str]:
    return [sys.executable, "-m", "adfg_warp.cli", "synth", "--out", str(out), "--category", "spray_bottle",
            "--scale-subset", "13,14", "--grasps", "3", "--steps", "25", "--keep-rejected", "--no-progress",
            "--set", "batch.unit_grasps_cpu=2", "--device", "cpu"]


def test_kill_9_then_resume_matches_an_uninterrupted_run(tmp_path):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    reference = tmp_path / "reference.h5"
    subprocess.run(_command(reference), check=True, env=env, capture_output=True, timeout=600)

    out = tmp_path / "killed.h5"
    child = subprocess.Popen(_command(out), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = tmp_path / "killed.h5.parts"
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and child.poll() is None:
        if journal.is_dir() and any(p.name.startswith("unit_") and p.name.endswith(".npz") and ".tmp" not in p.name
                                    for p in journal.iterdir()):
            break
        time.sleep(0.05)
    assert child.poll() is None, "the run finished before it could be killed; make it longer"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    partial = GraspStore.open(out)  # readable (repaired from the journal if the kill hit an HDF5 write)
    assert 0 < partial.grasp_count() < 6 and not partial.attrs()["complete"]

    subprocess.run(_command(out), check=True, env=env, capture_output=True, timeout=600)
    a, b = GraspStore.open(reference).read_grasps(), GraspStore.open(out).read_grasps()
    assert len(a["q"]) == len(b["q"]) == 6
    assert GraspStore.open(out).attrs()["complete"] and not journal.exists()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
