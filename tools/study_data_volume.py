"""The paper's data-volume study: train on N grasps per category (N = 0.1k … 10k), test on one fixed test set.

    python tools/study_data_volume.py --train big_train.h5 --test test.h5 --out-dir runs/volume --device cuda:0 \
        --steps 20000 --batch-size 256 [--volumes 100,300,500,1000,3000,10000] [any tools/learning_run.py option]

Each volume trains its own model (``--set data.grasps_per_category=N``: a seeded subset of the training split's
grasps of every category) and is evaluated on the same test set's unseen objects. Prints a table on stderr and one
JSON line (per volume: the learning_run result) on stdout.
"""

from __future__ import annotations

import json
import sys

from learning_run import parser, quiet_warp, run


def main(argv: list[str] | None = None) -> dict:
    p = parser()
    p.add_argument("--volumes", default="100,300,500,1000,3000,10000", help="grasps per category, comma list")
    args = p.parse_args(argv)
    base, rows = args.out_dir, {}
    for n in [int(v) for v in args.volumes.split(",")]:
        args.out_dir = f"{base}/n{n}"
        sets = list(args.set)
        args.set = [*sets, f"data.grasps_per_category={n}"]
        rows[n] = run(args)
        args.set = sets
        for refine, e in rows[n]["evaluate"].items():
            o = e["overall"]
            print(f"N={n:6d} refine={refine:>3s} train_grasps={rows[n]['train']['train_grasps']:7d} SR={o['sr']} "
                  f"d_G={o['d_g']:.4f} d_F={o['d_f']:.4f} d_IP={o['d_ip']:.4f} d_SP={o['d_sp']:.4f}", file=sys.stderr)
    return {"study": "data_volume", "volumes": rows}


if __name__ == "__main__":
    quiet_warp()
    print(json.dumps(main(), sort_keys=True, default=str))
