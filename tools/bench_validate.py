"""Throughput of the six-axis test: ``python tools/bench_validate.py --device cpu --grasps 8``.

Validates ``--grasps`` perturbed copies of a hand-made Allegro grasp of a 5 × 10 × 5 cm box with the default
``configs/validation.yaml`` (one world per grasp, ``worlds_per_batch[_cuda]`` worlds per simulation), after a
1-grasp warm-up that pays Warp's kernel compilation; prints one JSON line with wall time, grasps/s, seconds per
grasp and the seconds of the model build, the settle phase and the six push phases.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--grasps", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)

    import trimesh
    import warp as wp

    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.objects.asset import ObjectAsset
    from adfg_warp.timing import StageTimes
    from adfg_warp.validation.six_axis import SixAxisConfig, validate_grasps

    wp.config.log_level = wp.LOG_WARNING
    device = resolve_device(args.device)
    cfg = SixAxisConfig.from_dict(load_stage_config("validation", None, args.overrides)["six_axis"])
    spec = load_hand_spec("allegro")
    mesh = trimesh.creation.box(extents=(0.05, 0.1, 0.05)).subdivide()
    labels = np.where(mesh.triangles_center[:, 0] > 0.024, 2, 1).astype(np.int8)
    asset = ObjectAsset("bench_box", "bench", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)
    rng = np.random.default_rng(args.seed)
    base = np.concatenate([[-0.045, 0.0, -0.04], [1, 0, 0, 0, 1, 0], [0, 0.5, 0.5, 0.5] * 3 + [1.2, 0.3, 0.3, 0.3]])
    q = np.tile(base, (args.grasps, 1))
    q[:, 0:3] += rng.uniform(-0.005, 0.005, size=(args.grasps, 3))
    q[:, 9:] += rng.uniform(-0.1, 0.1, size=(args.grasps, spec.dof_count))
    q = q.astype(np.float32)
    obj = np.zeros(args.grasps, dtype=np.int64)
    t0 = time.perf_counter()
    validate_grasps(spec, [asset], q[:1], obj[:1], cfg, device)
    warmup = time.perf_counter() - t0
    times = StageTimes(device)
    t0 = time.perf_counter()
    result = validate_grasps(spec, [asset], q, obj, cfg, device, times=times)
    seconds = time.perf_counter() - t0
    steps = cfg.settle_steps + 6 * cfg.phase_steps
    print(json.dumps({"device": device, "grasps": args.grasps, "seconds": round(seconds, 3),
                      "grasps_per_s": round(args.grasps / seconds, 4),
                      "seconds_per_grasp": round(seconds / args.grasps, 4), "steps": steps,
                      "ms_per_step": round(1000 * seconds / steps, 3), "warmup_seconds": round(warmup, 3),
                      "worlds_per_simulation": cfg.batch_size(device), "cuda_graph": cfg.cuda_graph,
                      "timings_s": times.rounded(),
                      "success_rate": float(result.success.mean())}))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
