"""The run log: Foxglove schemas read back with the mcap reader, truncated and SIGKILLed files still readable."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from adfg_warp.executor.mcap_log import LogError, RunLog, point_cloud_msg, points_from_msg, read_log, summary


def _write(path, flush_every=None):
    log = RunLog(path, chunk_size=1 << 30)
    log.metadata("run", {"git_rev": "abc", "config": {"a": 1}})
    pts = np.arange(30, dtype=np.float32).reshape(10, 3)
    for k in range(4):
        log.write("/camera/view0/points", "foxglove.PointCloud", k, point_cloud_msg(k, pts + k))
        log.log(k, "info", f"step {k}")
        if flush_every and k % flush_every == 0:
            log.flush()
    return log


def test_round_trip_with_mcap_reader(tmp_path):
    from mcap.reader import make_reader

    path = tmp_path / "a.mcap"
    _write(path).close()
    with open(path, "rb") as f:
        reader = make_reader(f)
        s = reader.get_summary()
        schemas = {ch.topic: s.schemas[ch.schema_id] for ch in s.channels.values()}
        assert {t: sc.name for t, sc in schemas.items()} == {"/camera/view0/points": "foxglove.PointCloud",
                                                             "/log": "foxglove.Log"}
        assert all(sc.encoding == "jsonschema" for sc in schemas.values())
        assert all(ch.message_encoding == "json" for ch in s.channels.values())
        assert s.statistics.message_count == 8
        meta = list(reader.iter_metadata())
        assert meta[0].name == "run" and json.loads(meta[0].metadata["config"]) == {"a": 1}
    log = read_log(path)
    assert log.complete and log.counts() == {"/camera/view0/points": 4, "/log": 4}
    np.testing.assert_array_equal(points_from_msg(log.topic("/camera/view0/points")[2]),
                                  np.arange(30, dtype=np.float32).reshape(10, 3) + 2)
    assert json.loads(json.dumps(summary(path)))["channels"]["/log"] == {"schema": "foxglove.Log", "count": 4}


def test_truncated_file_reads_up_to_its_last_chunk(tmp_path):
    path = tmp_path / "b.mcap"
    log = _write(path, flush_every=2)  # chunks end after steps 0 and 2; step 3 is still in memory
    size = path.stat().st_size
    log.close()
    data = path.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: size + 40])  # cut inside the chunk that close() wrote
    cut = read_log(tmp_path / "cut.mcap")
    assert not cut.complete and cut.counts() == {"/camera/view0/points": 3, "/log": 3}


def test_sigkilled_run_leaves_a_readable_file(tmp_path):
    path = tmp_path / "killed.mcap"
    code = textwrap.dedent(f"""
        import os, signal, numpy as np
        from adfg_warp.executor.mcap_log import RunLog, point_cloud_msg
        log = RunLog({str(path)!r})
        log.metadata("run", {{"git_rev": "x"}})
        for k in range(5):
            log.write("/camera/view0/points", "foxglove.PointCloud", k, point_cloud_msg(k, np.zeros((4, 3))))
            log.log(k, "info", f"trial {{k}}: perceive")
            log.flush()
        log.write("/log", "foxglove.Log", 9, {{"message": "never flushed"}})
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    log = read_log(path)
    assert not log.complete
    assert log.counts() == {"/camera/view0/points": 5, "/log": 5}
    assert log.metadata["run"]["git_rev"] == "x"


def test_not_a_log(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"hello world, not mcap")
    with pytest.raises(LogError, match="not an MCAP run log"):
        read_log(bad)
    with pytest.raises(LogError, match="no such run log"):
        read_log(tmp_path / "missing.mcap")
    assert os.path.exists(bad)
