"""``adfg-warp synth --ray``: on a local 2-worker cluster the dataset equals a local run bit for bit, also when a
worker dies mid-unit (Ray retries it) and when the driver is SIGKILLed and the same command is run again."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import h5py
import pytest
from conftest import SYNTH, assert_same_dataset, run_cli

from adfg_warp.dataset.store import GraspStore


def test_ray_run_equals_local_run(ray_address, local_dataset, tmp_path, capsys):
    out = tmp_path / "ray.h5"
    summary = run_cli(capsys, [*SYNTH, "--out", str(out), "--ray"])
    assert_same_dataset(local_dataset, out)
    assert summary["units_run"] == 8 and summary["grasps_run"] == 16
    workers = summary["ray"]["workers"]
    assert sum(w["units"] for w in workers) == 8 and sum(w["grasps"] for w in workers) == 16
    assert all(w["seconds"] > 0 and w["node_id"] and w["worker_id"] for w in workers)
    assert summary["ray"]["resources"]["CPU"] == 2
    assert not (tmp_path / "ray.h5.parts").exists()  # complete: checked against the journal, journal removed


def test_ray_run_of_stored_assets_equals_local_run(ray_address, tmp_path, capsys):
    """Assets of a --mesh-dir are read by the driver and reach the workers through Ray's object store."""
    from adfg_warp.objects.generators import generate
    from adfg_warp.objects.store import save_assets

    save_assets([generate("stapler", 3), generate("drill", 4)], tmp_path / "assets")
    args = ["synth", "--device", "cpu", "--mesh-dir", str(tmp_path / "assets"), "--category", "stapler,drill",
            "--scale-subset", "2", "--grasps", "2", "--steps", "10", "--keep-rejected", "--no-progress",
            "--set", "batch.unit_grasps_cpu=2", "--json"]
    run_cli(capsys, [*args, "--out", str(tmp_path / "local.h5")])
    summary = run_cli(capsys, [*args, "--out", str(tmp_path / "ray.h5"), "--ray"])
    assert summary["units_run"] == 2
    assert_same_dataset(tmp_path / "local.h5", tmp_path / "ray.h5")


def test_worker_lost_mid_unit_is_retried(ray_address, crash_marker, local_dataset, tmp_path, capsys):
    crash_marker.unlink()  # armed: the first worker to finish unit CRASH_UNIT dies before returning it
    out = tmp_path / "ray.h5"
    summary = run_cli(capsys, [*SYNTH, "--out", str(out), "--ray"])
    assert crash_marker.read_text().strip().isdigit(), "no worker was killed: the test hook did not run"
    assert summary["units_run"] == 8
    assert_same_dataset(local_dataset, out)


def test_killed_driver_resumes_with_the_same_command(ray_address, local_dataset, tmp_path, capsys):
    out = tmp_path / "ray.h5"
    command = [sys.executable, "-m", "adfg_warp.cli", *SYNTH, "--out", str(out), "--ray", ray_address]
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    journal = tmp_path / "ray.h5.parts"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and child.poll() is None:
        if journal.is_dir() and any(p.name.startswith("unit_") and ".tmp" not in p.name for p in journal.iterdir()):
            break
        time.sleep(0.01)
    assert child.poll() is None, f"the driver ended before it could be killed: {child.stderr.read().decode()[-500:]}"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    child.stderr.close()
    partial = GraspStore.open(out)  # readable (repaired from the journal if the kill hit an HDF5 write)
    assert 0 < partial.grasp_count() < 16 and not partial.attrs()["complete"]

    # The same command again (in this process: it connects to the same cluster, whose workers are already warm).
    summary = run_cli(capsys, [*SYNTH, "--out", str(out), "--ray", ray_address])
    assert summary["resumed"] and 0 < summary["units_run"] < 8
    assert_same_dataset(local_dataset, out)
    with h5py.File(out, "r") as f:
        assert f.attrs["complete"]


def test_ray_run_of_a_finished_dataset_changes_nothing(ray_address, local_dataset, tmp_path, capsys):
    out = tmp_path / "ray.h5"
    out.write_bytes(local_dataset.read_bytes())
    summary = run_cli(capsys, [*SYNTH, "--out", str(out), "--ray"])
    assert summary["resumed"] and summary["units_run"] == 0 and summary["ray"]["workers"] == []
    assert out.read_bytes() == local_dataset.read_bytes()


@pytest.mark.parametrize("command", ["synth", "validate"])
def test_without_ray_installed_the_flag_says_how_to_install(command, local_dataset, tmp_path, capsys, monkeypatch):
    from adfg_warp.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError, as where it is not installed
    if command == "synth":
        target = tmp_path / "x.h5"
        args = [*SYNTH, "--out", str(target), "--ray"]
    else:
        target = tmp_path / "v.h5"
        target.write_bytes(local_dataset.read_bytes())
        args = ["validate", str(target), "--device", "cpu", "--ray"]
    before = target.read_bytes() if target.exists() else None
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'pip install -e ".[ray]"' in err[0], err
    assert (target.read_bytes() if target.exists() else None) == before  # nothing written
    assert not target.with_name(target.name + ".parts").exists()
