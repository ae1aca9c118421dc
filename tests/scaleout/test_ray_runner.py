"""The shared Ray glue: results in submission order whatever order the tasks finish in, a project error raised in a
task comes back as itself (one line from the CLI, exit 2), and a unit's resources follow the device."""

from __future__ import annotations

import pytest

from adfg_warp.errors import ConfigError
from adfg_warp.scaleout.ray_runner import in_order, task_options, worker_device


def test_results_come_back_in_submission_order(ray_address):
    import ray

    def late_first(i: int) -> int:  # defined here: Ray ships it by value
        import time

        time.sleep(0.05 * (4 - i))  # the first item finishes last
        return 10 * i

    task = ray.remote(late_first).options(**task_options("cpu"))
    submitted = []

    def submit(i):
        submitted.append(i)
        return task.remote(i)

    got = list(in_order(ray, submit, range(5), 2))
    assert got == [(i, 10 * i) for i in range(5)] and submitted == list(range(5))


def test_a_project_error_in_a_task_is_raised_as_itself(ray_address):
    import ray

    def refuse(i: int) -> int:
        from adfg_warp.errors import ConfigError

        if i == 1:
            raise ConfigError("unit 1: bad input")
        return i

    task = ray.remote(refuse).options(**task_options("cpu"))
    seen = []
    with pytest.raises(ConfigError, match="unit 1: bad input") as info:
        for _item, value in in_order(ray, task.remote, range(3), 2):
            seen.append(value)
    assert type(info.value) is ConfigError and seen == [0]


def test_unit_resources_follow_the_device():
    assert task_options("cpu")["num_cpus"] == 1 and "num_gpus" not in task_options("cpu")
    assert task_options("cuda:1")["num_gpus"] == 1 and "num_cpus" not in task_options("cuda:1")
    assert task_options("cpu")["max_retries"] >= 1 and task_options("cpu")["retry_exceptions"] is False
    assert worker_device("cpu") == "cpu" and worker_device("cuda:3") == "cuda:0"  # Ray hands a task its one GPU
