"""Kill-anywhere: SIGKILLed `synth` / `validate` runs, re-run, equal an uninterrupted run bit for bit; two `synth`
processes on one --out: the second is refused (exit 2, one line) and nothing is duplicated.

The short version runs here (a few kills); ``ADFG_WARP_KILLS=200,100`` runs the full one (synth, validate kills),
as ``python tools/kill_anywhere.py`` does.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
from kill_anywhere import differences, run, synth_command

from adfg_warp.dataset.store import GraspStore


def test_killed_runs_resume_to_the_uninterrupted_result(tmp_path):
    synth_kills, validate_kills = (int(x) for x in os.environ.get("ADFG_WARP_KILLS", "2,1").split(","))
    result = run(synth_kills, validate_kills, tmp_path, seed=int(os.environ.get("ADFG_WARP_KILLS_SEED", "1")))
    for stage in ("synth", "validate"):
        log = result[stage]
        assert log["kills"] >= (synth_kills if stage == "synth" else validate_kills)
        assert not log["differences"], log["differences"]
        assert not log["unrecoverable"] and not log["failed_reruns"] and not log["leftovers"], log
    assert result["ok"]


def test_differences_sees_one_changed_value(tmp_path):
    import h5py

    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    for path in (a, b):
        with h5py.File(path, "w") as f:
            f["grasps/d_g"] = np.zeros(3, np.float32)
            f.attrs["created"] = str(path)  # ignored: differs between any two runs
    assert differences(a, b) == []
    with h5py.File(b, "a") as f:
        f["grasps/d_g"][1] = 1e-9
    assert differences(a, b) == ["/grasps/d_g"]


def test_second_synth_on_one_out_is_refused(tmp_path):
    out = tmp_path / "d.h5"
    first = subprocess.Popen(synth_command(out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lock = tmp_path / "d.h5.lock"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and first.poll() is None:
        if lock.exists() and f"pid {first.pid}" in lock.read_text():
            break
        time.sleep(0.02)
    # Freeze the first writer while it holds the lock, so that the second run meets it whatever this box's speed.
    os.kill(first.pid, signal.SIGSTOP)
    try:
        assert first.poll() is None, "the first run ended before the second started; make it longer"
        second = subprocess.run(synth_command(out), capture_output=True, text=True, timeout=300)
    finally:
        os.kill(first.pid, signal.SIGCONT)
    assert second.returncode == 2
    err = second.stderr.strip().splitlines()
    assert len(err) == 1 and f"in use by pid {first.pid}" in err[0] and "nothing was changed" in err[0]
    assert first.wait(timeout=300) == 0, first.stderr.read()
    store = GraspStore.open(out)
    progress = store.read_progress()
    assert sorted(progress["unit_id"].tolist()) == [0, 1, 2] and store.grasp_count() == 6
    assert store.attrs()["complete"] and store.verify().clean
