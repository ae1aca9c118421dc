"""Certified functional grasps per second: synthesize, validate, count what holds and presses its functional part.

    python tools/certified_rate.py --device cuda:0 --collider sdf -- --hand shadow --category all --objects 7 \
        --scales 15 --grasps 200 --seed 7001

Runs ``adfg-warp synth`` (the arguments after ``--``) into ``--out``, then ``adfg-warp validate`` of its accepted
grasps, then ``adfg-warp dataset report``, each as the user would, and prints one JSON line:

* ``made``, ``accepted``, ``validated``, ``success``, ``func_success`` (counts) and the stage wall times
  (``synth_s``: synth's own ``wall_s``; ``validate_s``: validate's ``seconds``; start-up of the processes excluded);
* ``certified_func_per_s`` = func_success / (synth_s + validate_s): the figure a user gets running the two stages
  one after the other (made × accepted × functional success per second of both); ``synth_grasps_per_s`` and
  ``validate_grasps_per_s`` say which stage caps it;
* ``per_category``: the same counts per category (from the report, with the settle bound on).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path


def _cli(args: list[str]) -> dict:
    """Run one ``adfg-warp`` command with ``--json`` and return its last JSON line (exit on failure)."""
    done = subprocess.run([sys.executable, "-m", "adfg_warp.cli", *args, "--json"], capture_output=True, text=True)
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        raise SystemExit(f"certified_rate: `adfg-warp {' '.join(args)}` failed (exit {done.returncode})")
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure(synth_args: list[str], *, device: str, collider: str | None, out: Path, workers: int = 0) -> dict:
    """Synthesize, validate and report into ``out``; the counts, times and rates of the module docstring."""
    out.mkdir(parents=True, exist_ok=True)
    data = out / "certified.h5"
    synth = _cli(["synth", *synth_args, "--device", device, "--out", str(data), "--overwrite", "--no-progress"])
    print(json.dumps({"synth": synth}, sort_keys=True), file=sys.stderr, flush=True)  # kept if validate is cut off
    validate_args = ["validate", str(data), "--device", device]
    if collider:
        validate_args += ["--collider", collider]
    if workers > 1:
        validate_args += ["--workers", str(workers)]
    valid = _cli(validate_args)
    report = _cli(["dataset", "report", str(data)])
    synth_s, validate_s = float(synth["wall_s"]), float(valid["seconds"])
    func = int(valid["func_success"])
    per_category = {}
    for g in report["groups"]:
        if g.get("scales") != "all" or not g.get("validated"):
            continue
        n = int(g["validated"])
        per_category[g["category"]] = {"accepted": int(g["accepted"]), "validated": n,
                                       "success": round(n * g["sr"]), "func_success": round(n * g["sr_func"])}
    return {"device": device, "collider": collider or "config", "synth_args": synth_args,
            "made": int(synth["grasps_run"]), "accepted": int(synth["accepted"]),
            "validated": int(valid["validated"]), "success": int(valid["success"]), "func_success": func,
            "synth_s": round(synth_s, 3), "validate_s": round(validate_s, 3),
            "synth_grasps_per_s": round(int(synth["grasps_run"]) / synth_s, 1) if synth_s > 0 else None,
            "validate_grasps_per_s": round(int(valid["validated"]) / validate_s, 1) if validate_s > 0 else None,
            "certified_func_per_s": round(func / (synth_s + validate_s), 3) if synth_s + validate_s > 0 else None,
            "per_category": per_category}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    own, synth_args = (argv[:argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv else (argv, [])
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--device", default="cpu")
    p.add_argument("--collider", choices=("mesh", "sdf"), default=None, help="six_axis.collider (default: config)")
    p.add_argument("--workers", type=int, default=0, help="validate --workers (CPU only)")
    p.add_argument("--out", default="certified_run", help="folder for the dataset")
    args = p.parse_args(own)
    print(json.dumps(measure(synth_args, device=args.device, collider=args.collider, out=Path(args.out),
                             workers=args.workers), sort_keys=True))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
