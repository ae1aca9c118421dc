"""What every command shares: Warp starts without the no-CUDA-driver line (other native lines still show), and with
``--json`` stdout holds the JSON line only (no progress bars)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import adfg_warp.device as device
from adfg_warp.cli import main


def test_init_warp_drops_only_the_no_driver_line(monkeypatch, capfd):
    def fake_init() -> None:  # what Warp's native library writes to file descriptor 2 on a CPU-only machine
        os.write(2, device.NO_DRIVER_LINE + b". GPU execution will not be available.\n")
        os.write(2, b"Warp CUDA error: something real\n")

    monkeypatch.setattr(device, "_warp_initialized", lambda: False)
    monkeypatch.setattr(device.wp, "init", fake_init)
    device.init_warp()
    captured = capfd.readouterr()
    assert captured.err == "Warp CUDA error: something real\n" and captured.out == ""


def test_a_fresh_process_prints_no_cuda_driver_line():
    code = ("import warp as wp; wp.config.log_level = wp.LOG_WARNING  # as the CLI does: no init banner\n"
            "from adfg_warp.device import resolve_device; print(resolve_device(None))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stderr == "" and run.stdout in ("cpu\n", "cuda:0\n")


def test_synth_json_turns_progress_off_and_prints_only_json(monkeypatch, capfd, tmp_path):
    import adfg_warp.synthesis.pipeline as pipeline

    seen = {}

    def fake_run(req):
        seen["progress"] = req.progress
        return {"out": str(req.out), "grasps_run": 0, "accepted": 0, "dataset_grasps": 1, "grasps_per_s": None}

    monkeypatch.setattr(pipeline, "run_synth", fake_run)
    base = ["synth", "--device", "cpu", "--category", "drill", "--out", str(tmp_path / "g.h5")]
    assert main([*base, "--json"]) == 0
    captured = capfd.readouterr()
    assert seen["progress"] is False and json.loads(captured.out)["dataset_grasps"] == 1
    assert len(captured.out.splitlines()) == 1
    assert main(base) == 0 and seen["progress"] is True
    assert main([*base, "--no-progress"]) == 0 and seen["progress"] is False


def test_assets_generate_json_has_no_bar(tmp_path, capfd):
    assert main(["assets", "generate", "--category", "drill", "--out", str(tmp_path), "--json"]) == 0
    captured = capfd.readouterr()
    assert captured.err == "" and json.loads(captured.out)["count"] == 1
