"""``adfg-warp validate FILE --ray``: the results written through the cluster equal a local run's, field by field."""

from __future__ import annotations

from conftest import assert_same_dataset, run_cli

VALIDATE = ["--device", "cpu", "--all", "--limit", "2", "--set", "six_axis.settle_time=0.1",
            "--set", "six_axis.phase_time=0.04", "--json"]
"""2 grasps, short phases: one simulation in one process."""

ONE_WORLD = ["--set", "six_axis.worlds_per_batch=1"]
"""One simulation per grasp, so the cluster runs 2 tasks (a grasp's result does not depend on its batch)."""


def test_ray_validation_equals_local_validation(ray_address, local_dataset, tmp_path, capsys):
    local, remote = tmp_path / "local.h5", tmp_path / "ray.h5"
    for path in (local, remote):
        path.write_bytes(local_dataset.read_bytes())
    ran = run_cli(capsys, ["validate", str(local), *VALIDATE])
    summary = run_cli(capsys, ["validate", str(remote), *VALIDATE, *ONE_WORLD, "--ray"])
    assert ran["validated"] == summary["validated"] == 2
    assert_same_dataset(local, remote)
    workers = summary["ray"]["workers"]
    assert sum(w["units"] for w in workers) == 2 and sum(w["grasps"] for w in workers) == 2
    again = run_cli(capsys, ["validate", str(remote), *VALIDATE, *ONE_WORLD, "--ray"])  # resumes: nothing left
    assert again["validated"] == 0 and again["already_validated"] == 2 and again["ray"]["workers"] == []


def test_ray_refuses_workers_and_record(local_dataset, tmp_path, capsys):
    from adfg_warp.cli import main

    target = tmp_path / "v.h5"
    target.write_bytes(local_dataset.read_bytes())
    for extra in (["--workers", "2"], ["--record", str(tmp_path / "run.usd")]):
        capsys.readouterr()
        assert main(["validate", str(target), "--device", "cpu", "--ray", *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--ray" in err[0] and extra[0] in err[0], err
    assert target.read_bytes() == local_dataset.read_bytes() and not (tmp_path / "run.usd").exists()
