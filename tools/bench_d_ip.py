"""d_IP of a dataset's grasps two ways, timed: the hand's collision primitives (branch and bound, the filter's d_IP)
and the hand surface samples (the former d_IP, now ``d_ip_surface``).

    python tools/bench_d_ip.py grasps.h5 --device cpu          # every grasp of the file, accepted or not
    python tools/bench_d_ip.py grasps.h5 --device cuda:0 --tile 64  # the same grasps 64 times (a GPU-sized batch)

Reads a copy of FILE (the original is not locked or changed). Prints one JSON line: grasps, seconds of each method
(after a warm-up call that pays compilation), SDF queries (patches) per grasp, and the depth quantiles [mm].
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from adfg_warp.energy import HandGeometry, exact_penetration_depth  # noqa: E402
from adfg_warp.energy.penetration import primitive_penetration_depth  # noqa: E402
from adfg_warp.hands.fk import HandFK  # noqa: E402
from adfg_warp.hands.model import HandModel  # noqa: E402
from adfg_warp.objects.model import ObjectModel  # noqa: E402
from adfg_warp.validation.commands import load_validation_inputs  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--tile", type=int, default=1, help="repeat the grasps this many times in one batch")
    args = ap.parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING
    wp.init()
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "copy.h5"
        shutil.copyfile(args.file, copy)
        inputs = load_validation_inputs(str(copy), all_grasps=True)
        inputs.store.close()
    d = args.device
    q = np.tile(inputs.q, (args.tile, 1)).astype(np.float32)
    obj = np.tile(inputs.grasp_object, args.tile).astype(np.int32)
    hand = HandModel.from_spec(inputs.spec, d)
    geometry = HandGeometry.from_hand_model(hand, d)
    objects = ObjectModel.build(inputs.assets, d, point_count=64, sdf_res=64)
    fk = HandFK(hand, len(q), requires_grad=False)
    fk.forward(wp.array(q, dtype=float, device=d))
    surface, _ = fk.points("surface")
    grasp_object = wp.array(obj, dtype=wp.int32, device=d)

    def timed(fn):
        fn()  # warm-up: compilation
        wp.synchronize_device(d)
        t0 = time.perf_counter()
        out = fn()
        wp.synchronize_device(d)
        return out, time.perf_counter() - t0

    stats: dict = {}
    new, t_new = timed(lambda: primitive_penetration_depth(objects, geometry, grasp_object, fk.link_q, stats=stats))
    old, t_old = timed(lambda: exact_penetration_depth(objects, grasp_object, surface))
    B = len(q)
    pct = [50, 90, 99, 100]
    print(json.dumps({
        "file": args.file, "device": d, "grasps": B, "primitive_s": round(t_new, 4), "surface_s": round(t_old, 4),
        "patches_per_grasp": round(stats["patches"] / B, 1), "levels": stats["levels"],
        "primitive_mm": dict(zip(map(str, pct), np.percentile(new * 1e3, pct).round(3).tolist())),
        "surface_mm": dict(zip(map(str, pct), np.percentile(old * 1e3, pct).round(3).tolist())),
        "primitive_mean_mm": round(float(new.mean() * 1e3), 3), "surface_mean_mm": round(float(old.mean() * 1e3), 3),
    }))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
