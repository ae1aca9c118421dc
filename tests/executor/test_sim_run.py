"""A short simulated run end to end (dataset grasps → sim driver → MCAP), its channels, schemas and message counts
read back with the mcap reader, the replay driver reproducing the logged perception, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adfg_warp.cli import main
from adfg_warp.executor.mcap_log import pose_from_msg, read_log

SHORT = ["--hold", "0.1", "--set", "pipeline.move_time=0.2", "--set", "pipeline.close_time=0.1"]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("exec") / "lotion.h5"
    assert main(["synth", "--category", "lotion_bottle", "--objects", "1", "--scales", "3", "--scale-subset", "1",
                 "--grasps", "6", "--out", str(out), "--no-progress"]) == 0
    return out


@pytest.fixture(scope="module")
def run(dataset, tmp_path_factory):
    log = tmp_path_factory.mktemp("exec") / "run.mcap"
    assert main(["execute", "--grasps-from", str(dataset), "--trials", "1", "--seed", "1", "--log", str(log),
                 *SHORT]) == 0
    return log


def test_sim_run_channels_schemas_and_counts(run):
    from mcap.reader import make_reader

    with open(run, "rb") as f:
        reader = make_reader(f)
        s = reader.get_summary()
        topics = {ch.topic: (s.schemas[ch.schema_id].name, s.schemas[ch.schema_id].encoding, ch.message_encoding)
                  for ch in s.channels.values()}
        counts = {s.channels[c].topic: n for c, n in s.statistics.channel_message_counts.items()}
        run_meta = next(m for m in reader.iter_metadata() if m.name == "run").metadata
    expected = {"/tf": "foxglove.FrameTransforms", "/joint_states": "adfg_warp.JointState",
                "/joint_commands": "adfg_warp.JointState", "/perception/icp": "adfg_warp.IcpResult",
                "/scene": "foxglove.SceneUpdate", "/forces": "adfg_warp.ForceReading", "/log": "foxglove.Log",
                "/outcome": "adfg_warp.TrialOutcome", "/supports": "adfg_warp.Supports",
                **{f"/camera/view{k}/points": "foxglove.PointCloud" for k in range(4)},
                **{f"/camera/view{k}/calib": "foxglove.CameraCalibration" for k in range(4)}}
    assert {t: v[0] for t, v in topics.items()} == expected
    assert all(v[1:] == ("jsonschema", "json") for v in topics.values())
    log = read_log(run)
    outcome = log.topic("/outcome")
    assert len(outcome) == 1 and outcome[0]["reason"] in ("held", "dropped")  # the trial ran through to the hold
    # one trial that executed: perceive + 5 motions + hold; two captures (perception, held check)
    assert counts["/joint_commands"] == 5
    assert counts["/joint_states"] == 7 and counts["/tf"] == 7 + 2  # + the cameras' frames at each capture
    assert counts["/perception/icp"] == counts["/scene"] == counts["/forces"] == counts["/outcome"] == 1
    x, y, top, half = json.loads(run_meta["pedestal"])  # the default support: the one post, logged per trial
    assert log.topic("/supports")[0]["boxes"] == [[x, y, top, half, half, 0.0]]
    assert all(counts[f"/camera/view{k}/{c}"] == 2 for k in range(4) for c in ("points", "calib"))
    calib = log.topic("/camera/view0/calib")[0]
    assert calib["frame_id"] == "camera/view0" and len(calib["K"]) == 9 and len(calib["P"]) == 12
    phases = [m["message"].split(": ", 1)[1] for m in log.topic("/log") if m["message"].startswith("trial 0: ")]
    assert [p for p in phases if " " not in p] == ["perceive", "preshape", "pregrasp", "approach", "grasp", "lift",
                                                     "hold"]
    assert "git_rev" in run_meta and json.loads(run_meta["config"])["pipeline"]["hold_time"] == 0.1
    frames = {t["child_frame_id"] for t in log.topic("/tf")[0]["transforms"]}
    assert {"wrist", "object_true", "arm/shoulder_pan", "arm/wrist_3"} <= frames
    icp = log.topic("/perception/icp")[0]
    assert icp["fitness"] > 0.9
    true = pose_from_msg({"position": log.topic("/tf")[0]["transforms"][-1]["translation"],
                          "orientation": log.topic("/tf")[0]["transforms"][-1]["rotation"]})
    assert np.linalg.norm(pose_from_msg(icp["pose"])[:3, 3] - true[:3, 3]) < 0.003


def test_replay_reproduces_the_logged_perception(run, dataset, tmp_path):
    out = tmp_path / "replay.mcap"
    assert main(["execute", "--driver", f"replay:{run}", "--grasps-from", str(dataset), "--trials", "1",
                 "--log", str(out)]) == 0
    logged = read_log(run).topic("/perception/icp")
    again = read_log(out).topic("/perception/icp")
    assert len(again) == len(logged) == 1
    for key in ("fitness", "residual", "points", "starts", "pose"):
        assert again[0][key] == logged[0][key], key
    from adfg_warp.executor.replay_driver import ReplayDriver

    drv = ReplayDriver(run)
    drv.begin_trial(0)
    frames = drv.capture()  # the cameras come back calibrated: intrinsics and poses from the log
    assert [(f.width, f.height) for f in frames] == [(160, 120)] * 4
    E = frames[0].extrinsics
    assert np.allclose(E[:3, :3] @ E[:3, :3].T, np.eye(3)) and E[2, 3] > 0.3  # a camera above the post
    cam = (frames[0].points - E[:3, 3]) @ E[:3, :3]  # every logged point projects into its own image
    uv = cam[:, :2] / cam[:, 2:] * frames[0].intrinsics[0, 0] + frames[0].intrinsics[:2, 2]
    assert np.all(cam[:, 2] > 0) and np.all((uv >= -1) & (uv <= [161, 121]))


def test_log_summary_cli(run, capsys):
    assert main(["log", "summary", str(run), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["complete"] and out["trials"] == 1 and out["channels"]["/outcome"]["count"] == 1
    icp = read_log(run).topic("/perception/icp")[0]
    (row,) = out["perception"]  # the estimate against the logged true pose (the first check of test_sim_run)
    assert row["fitness"] == icp["fitness"] and 0 <= row["error_mm"] < 3 and 0 <= row["error_deg"] < 3


def test_bad_input_exits_2(tmp_path, capsys):
    assert main(["execute", "--grasps-from", str(tmp_path / "none.txt"), "--log", str(tmp_path / "x.mcap")]) == 2
    assert "expected a dataset (.h5) or a model (.pt)" in capsys.readouterr().err
    assert main(["execute", "--grasps-from", str(tmp_path / "m.pt"), "--log", str(tmp_path / "x.mcap")]) == 2
    assert main(["log", "summary", str(tmp_path / "missing.mcap")]) == 2


def test_refusal_is_logged_and_the_driver_stopped(dataset, tmp_path, monkeypatch):
    from adfg_warp.executor.sim_driver import SimDriver

    stops, calls = [], []
    real = SimDriver.solve_ik

    def lift_nan(self, wrist, seed=None):  # IK of pregrasp, grasp, lift per candidate: the lift's comes back NaN
        q = real(self, wrist, seed)
        calls.append(1)
        return q if q is None or len(calls) % 3 else np.where(np.arange(6) == 1, np.nan, q)

    monkeypatch.setattr(SimDriver, "solve_ik", lift_nan)
    monkeypatch.setattr(SimDriver, "stop", lambda self: stops.append(1))
    log = tmp_path / "refused.mcap"
    assert main(["execute", "--grasps-from", str(dataset), "--trials", "1", "--seed", "1", "--log", str(log),
                 *SHORT]) == 0
    contents = read_log(log)
    refusals = [m["message"] for m in contents.topic("/log") if m["message"].startswith("refused")]
    assert refusals and refusals[0].startswith("refused arm command: non-finite value(s) at index [1]") and stops
    assert contents.topic("/outcome")[0]["reason"].startswith("refused")
    commands = contents.topic("/joint_commands")
    assert len(commands) == 4  # preshape, pregrasp, approach, grasp; the lift never reached the driver
    assert all(np.all(np.isfinite(c["position"])) for c in commands)


def test_ctrl_c_stops_the_driver_and_closes_a_valid_log(dataset, tmp_path, monkeypatch):
    from adfg_warp.executor.sim_driver import SimDriver

    stops = []

    def interrupt(self, seconds):
        raise KeyboardInterrupt

    monkeypatch.setattr(SimDriver, "wait", interrupt)
    monkeypatch.setattr(SimDriver, "stop", lambda self: stops.append(1))
    log = tmp_path / "interrupted.mcap"
    assert main(["execute", "--grasps-from", str(dataset), "--trials", "1", "--seed", "1", "--log", str(log),
                 *SHORT]) == 130
    contents = read_log(log)
    assert contents.complete and stops
    assert contents.topic("/log")[-1]["message"] == "interrupted: driver stopped"


def test_model_grasps_from_a_trained_network(dataset, tmp_path):
    from adfg_warp.executor.grasps import ModelGrasps
    from adfg_warp.hands import layout

    model = tmp_path / "m.pt"
    assert main(["train", str(dataset), "--out", str(model), "--steps", "2", "--batch-size", "4",
                 "--no-progress"]) == 0
    source = ModelGrasps(model, samples=4)
    a = source.candidates("lotion_bottle", None, 0.15)
    b = ModelGrasps(model, samples=4).candidates("lotion_bottle", None, 0.15)
    assert a.q.shape == (4, layout.q_width(source.spec.dof_count)) and np.all(np.isfinite(a.q))
    assert abs(a.asset.extent - 0.15) < 1e-9 and a.asset.category == "lotion_bottle"
    np.testing.assert_array_equal(a.q, b.q)  # seeded


def test_sigkilled_execute_leaves_a_readable_log(dataset, tmp_path):
    import signal
    import subprocess
    import sys
    import time

    log = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "adfg_warp.cli", "execute", "--grasps-from", str(dataset),
                             "--trials", "3", "--seed", "1", "--log", str(log), *SHORT],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            if log.exists() and log.stat().st_size > 0:
                try:
                    if read_log(log).topic("/perception/icp"):
                        break
                except Exception:
                    pass
            time.sleep(0.2)
        assert proc.poll() is None, "the run ended before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    contents = read_log(log)
    assert not contents.complete
    assert len(contents.topic("/perception/icp")) >= 1 and contents.counts()["/camera/view0/points"] >= 1
    assert "run" in contents.metadata


def test_sweep_aggregates_and_resumes_from_its_logs(dataset, tmp_path, monkeypatch, capsys):
    import adfg_warp.executor.run as run_module

    logs = tmp_path / "sweep"
    args = ["execute", "--sweep", "--grasps-from", str(dataset), "--category", "lotion_bottle", "--trials", "1",
            "--seed", "1", "--log", str(logs), "--json", *SHORT]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert first["units"] == 1 and first["trials"] == 1 and len(list(logs.glob("*.mcap"))) == 1
    outcome = first["runs"][0]["outcomes"][0]
    assert first["per_category"]["lotion_bottle"]["sr"] == float(outcome["success"])
    assert outcome["reason"] in first["reasons"] and first["latency"]["perception_s"]["n"] == 1
    monkeypatch.setattr(run_module, "execute", lambda **kw: pytest.fail("a complete log was run again"))
    assert main(args) == 0  # resumed: the complete log is read back
    again = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert again["runs"][0]["outcomes"] == first["runs"][0]["outcomes"]
    assert main([*args[:-len(SHORT)], "--object", "x"]) == 2  # --sweep takes categories, not one object


def test_closing_as_the_test_closes(dataset):
    """``pipeline.closing: test`` closes a dataset grasp with the six-axis test's squeeze (contact by default) on the
    candidates' object at its scale; ``flex_extra`` adds 0.2 rad on every inward-flexion joint."""
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.executor.pipeline import Closing
    from adfg_warp.hands import layout
    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.objects.asset import ObjectAsset
    from adfg_warp.synthesis.poses import six_axis_config
    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.squeeze import squeeze_object, squeeze_targets

    store = GraspStore.open(dataset)
    g = store.read_grasps()
    row = int(np.flatnonzero(g["accepted"])[0])
    vertices, faces, labels = store.object_mesh(int(g["object_index"][row]))
    store.close()
    factor = float(g["scale_factor"][row])
    asset = ObjectAsset("o", "lotion_bottle", np.asarray(vertices) * factor, np.asarray(faces), np.asarray(labels))
    spec = load_hand_spec("shadow")
    flex = np.asarray(hand_arrays_from_spec(spec).flexion_dof, np.float64)
    q = np.asarray(g["q"][row], np.float64)
    paper = Closing("flex_extra", spec, 0.2, asset, "cpu").targets(q)
    np.testing.assert_array_equal(paper, np.asarray(layout.joints(q)) + 0.2 * flex)
    test = Closing("test", spec, 0.2, asset, "cpu").targets(q)
    ref = squeeze_targets(spec, q.astype(np.float32)[None], [squeeze_object(vertices, faces, factor)],
                          np.zeros(1, np.int64), six_axis_config())[0]
    np.testing.assert_allclose(test, ref, atol=1e-6)  # the test's targets (samples scaled before or after: rounding)
    assert not np.allclose(test, paper, atol=1e-3)  # the contact squeeze is not a uniform +0.2 rad
    np.testing.assert_array_equal(test[flex == 0], np.asarray(layout.joints(q))[flex == 0])  # only flexion moves
    with pytest.raises(Exception, match="pipeline.closing"):
        Closing("bogus", spec, 0.2, asset, "cpu")
