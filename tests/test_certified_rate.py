"""tools/certified_rate.py: the figure is func_success / (synth + validate time), per category from the report."""

import certified_rate


def test_measure_combines_the_three_commands(monkeypatch, tmp_path):
    calls = []
    replies = {
        "synth": {"wall_s": 10.0, "grasps_run": 1000, "accepted": 300},
        "validate": {"seconds": 5.0, "validated": 300, "success": 240, "func_success": 150},
        "dataset": {"groups": [
            {"category": "drill", "scales": "all", "accepted": 100, "validated": 100, "sr": 0.8, "sr_func": 0.5},
            {"category": "drill", "scales": "0-4", "accepted": 10, "validated": 10, "sr": 1.0, "sr_func": 1.0},
            {"category": "stapler", "scales": "all", "accepted": 200, "validated": 200, "sr": 0.8, "sr_func": 0.5}]},
    }

    def fake_cli(args):
        calls.append(args)
        return replies[args[0]]

    monkeypatch.setattr(certified_rate, "_cli", fake_cli)
    r = certified_rate.measure(["--hand", "shadow"], device="cpu", collider="sdf", out=tmp_path, workers=2)
    assert [c[0] for c in calls] == ["synth", "validate", "dataset"]
    assert calls[0][:3] == ["synth", "--hand", "shadow"]
    assert "--collider" in calls[1] and "sdf" in calls[1] and "--workers" in calls[1]
    assert r["certified_func_per_s"] == 10.0           # 150 / (10 + 5)
    assert r["synth_grasps_per_s"] == 100.0 and r["validate_grasps_per_s"] == 60.0
    assert r["per_category"] == {"drill": {"accepted": 100, "validated": 100, "success": 80, "func_success": 50},
                                 "stapler": {"accepted": 200, "validated": 200, "success": 160, "func_success": 100}}
