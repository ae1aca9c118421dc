"""Kill-anywhere harness: SIGKILL ``adfg-warp synth`` and ``adfg-warp validate`` at random instants (a share of the
kills timed to land inside a dataset write), re-run the same command until it finishes, and compare the result with
an uninterrupted run, every dataset and attribute, bit for bit (CPU).

    python tools/kill_anywhere.py --synth-kills 200 --validate-kills 100 --workdir /tmp/kills   # the full run
    python tools/kill_anywhere.py --synth-kills 3 --validate-kills 2                            # a quick one

``tests/dataset/test_kill_anywhere.py`` runs a short version; set ``ADFG_WARP_KILLS=SYNTH,VALIDATE`` (e.g.
``200,100``) to run the full one under pytest. Prints one JSON line with the counts; exit 1 on any difference.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py

SYNTH_ARGS = ["synth", "--device", "cpu", "--category", "drill", "--objects", "1", "--scales", "15",
              "--scale-subset", "0,1,2", "--grasps", "2", "--steps", "20", "--keep-rejected", "--no-progress",
              "--set", "batch.unit_grasps_cpu=2"]
"""A tiny synthesis: 6 grasps in 3 work units (3 journal entries, 3 HDF5 appends, then the final check)."""

VALIDATE_ARGS = ["validate", "--device", "cpu", "--all", "--limit", "2", "--set", "six_axis.settle_time=0.02",
                 "--set", "six_axis.phase_time=0.01", "--set", "six_axis.worlds_per_batch=1"]
"""A tiny validation of 2 of those grasps: 2 batches, each one journalled update written into a copy of the file."""

_UNSTABLE_ATTRS = {"created", "git_rev"}


def _cli(args: list[str]) -> list[str]:
    return [sys.executable, "-m", "adfg_warp.cli", *args]


def synth_command(out: Path) -> list[str]:
    return _cli([*SYNTH_ARGS, "--out", str(out)])


def validate_command(path: Path) -> list[str]:
    return _cli([*VALIDATE_ARGS, str(path)])


def differences(a: Path, b: Path) -> list[str]:
    """Every dataset (values, dtype, shape) and root attribute (but ``created``, ``git_rev``) that differs."""
    out = []
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        names_a, names_b = [], []
        fa.visititems(lambda n, o: names_a.append(n) if isinstance(o, h5py.Dataset) else None)
        fb.visititems(lambda n, o: names_b.append(n) if isinstance(o, h5py.Dataset) else None)
        if sorted(names_a) != sorted(names_b):
            out.append(f"datasets differ: {sorted(set(names_a) ^ set(names_b))}")
        for name in sorted(set(names_a) & set(names_b)):
            x, y = fa[name][()], fb[name][()]
            if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
                out.append(f"/{name}")
        keys = (set(fa.attrs) | set(fb.attrs)) - _UNSTABLE_ATTRS
        out += [f"attr {k}" for k in sorted(keys) if str(fa.attrs.get(k)) != str(fb.attrs.get(k))]
    return out


def _leftovers(path: Path) -> list[str]:
    return sorted(p.name for p in path.parent.iterdir()
                  if p.name.startswith(path.name) and p.name not in (path.name, path.name + ".lock"))


def _entries(journal: Path, prefix: str) -> set[str]:
    try:
        return {n for n in os.listdir(journal) if n.startswith(prefix) and ".tmp" not in n}
    except FileNotFoundError:
        return set()


def _kill_once(cmd: list[str], journal: Path, prefix: str, rng: random.Random, run_s: float) -> str:
    """Start ``cmd``; kill it at a random instant (half the time 0–60 ms after a new journal entry appears, i.e.
    inside the HDF5 write that follows). Returns ('killed' or 'finished' (it ended first), 'write' or 'uniform')."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    child = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    mode = "write" if rng.random() < 0.5 else "uniform"
    if mode == "write":
        seen, target = _entries(journal, prefix), None
        wanted = rng.randint(1, 2)  # the 1st or 2nd write of this run
        while child.poll() is None and time.monotonic() - t0 < 4 * run_s + 60:
            now = _entries(journal, prefix)
            if now - seen:
                wanted -= 1
                seen = now | seen
                if wanted == 0:
                    target = time.monotonic() + rng.uniform(0.0, 0.06)
                    break
            time.sleep(0.001)
        if target is None:
            target = time.monotonic()
    else:
        target = t0 + rng.uniform(0.0, 1.1 * run_s)
    while child.poll() is None and time.monotonic() < target:
        time.sleep(0.0005)
    if child.poll() is not None:
        err = child.stderr.read().decode()
        child.stderr.close()
        if child.returncode != 0:
            raise RuntimeError(f"{cmd[3]} exited {child.returncode} before the kill: {err.strip()[-500:]}")
        return "finished", mode
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    child.stderr.close()
    return "killed", mode


def _chain(cmd, path: Path, prefix: str, rng: random.Random, run_s: float, kills_left: int, log: dict) -> None:
    """Kill runs of ``cmd`` up to 5 times in a row, checking after each kill that what is on disk can be recovered,
    then let one run finish."""
    from adfg_warp.dataset.store import GraspStore

    journal = path.with_name(path.name + ".parts")
    for _ in range(min(kills_left, rng.randint(1, 5))):
        outcome, mode = _kill_once(cmd, journal, prefix, rng, run_s)
        if outcome == "finished":
            log["finished_before_kill"] += 1
            break
        log["kills"] += 1
        log[f"kills_{mode}"] += 1
        if path.exists() or journal.exists():
            report = GraspStore(path).verify()
            log["damaged_after_kill"] += int(not report.intact)
            if report.unrepairable():
                log["unrecoverable"].append(report.unrepairable())
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        log["failed_reruns"].append(done.stderr.strip()[-500:])


def run(synth_kills: int, validate_kills: int, workdir: Path, seed: int = 0) -> dict:
    """The harness; returns the counts (``differences`` lists every mismatching field of every chain)."""
    rng = random.Random(seed)
    workdir.mkdir(parents=True, exist_ok=True)
    reference = workdir / "reference.h5"
    for p in workdir.glob("reference.h5*"):
        shutil.rmtree(p) if p.is_dir() else p.unlink()
    t0 = time.monotonic()
    subprocess.run(synth_command(reference), check=True, capture_output=True)
    synth_s = time.monotonic() - t0
    validated = workdir / "validated.h5"
    shutil.copy(reference, validated)
    t0 = time.monotonic()
    subprocess.run(validate_command(validated), check=True, capture_output=True)
    validate_s = time.monotonic() - t0
    result = {}
    for stage, kills, prefix in (("synth", synth_kills, "unit_"), ("validate", validate_kills, "update_")):
        log = {"kills": 0, "kills_write": 0, "kills_uniform": 0, "chains": 0, "finished_before_kill": 0,
               "damaged_after_kill": 0, "differences": [],
               "unrecoverable": [], "failed_reruns": [], "leftovers": []}
        start = time.monotonic()
        while log["kills"] < kills:
            work = workdir / f"{stage}.h5"
            for p in workdir.glob(f"{stage}.h5*"):
                shutil.rmtree(p) if p.is_dir() else p.unlink()
            if stage == "synth":
                cmd, expected, run_s = synth_command(work), reference, synth_s
            else:
                shutil.copy(reference, work)
                cmd, expected, run_s = validate_command(work), validated, validate_s
            _chain(cmd, work, prefix, rng, run_s, kills - log["kills"], log)
            log["chains"] += 1
            diff = differences(expected, work)
            if diff:
                log["differences"].append({"chain": log["chains"], "fields": diff})
            left = _leftovers(work)
            if left:
                log["leftovers"].append(left)
        log["seconds"] = round(time.monotonic() - start, 1)
        result[stage] = log
    result["uninterrupted_s"] = {"synth": round(synth_s, 2), "validate": round(validate_s, 2)}
    result["ok"] = all(not r["differences"] and not r["unrecoverable"] and not r["failed_reruns"]
                       and not r["leftovers"] for r in (result["synth"], result["validate"]))
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--synth-kills", type=int, default=200)
    parser.add_argument("--validate-kills", type=int, default=100)
    parser.add_argument("--workdir", default=None, help="scratch folder (default: a temporary one)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        result = run(args.synth_kills, args.validate_kills, Path(args.workdir or tmp), args.seed)
    print(json.dumps(result, default=str))
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
