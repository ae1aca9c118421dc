"""The paper's scale-generalisation study: train on subsets of the 15 scales, test at unseen interpolated scales.

    python tools/study_scales.py --train train.h5 --test test.h5 --out-dir runs/scales --device cuda:0 \
        --steps 20000 --batch-size 256 [--subsets "all;0,2,4,6,8,10,12,14;0,7,14"] [--test-scales 0.5,3.5,6.5,9.5,13.5]

Scale indices here are 0-based (0 … 14); the paper's unseen scales 1.5, 4.5, 7.5, 10.5, 14.5 are 1-based, i.e. the
default ``--test-scales`` 0.5, 3.5, 6.5, 9.5, 13.5: sizes between two grid sizes (log-interpolated), which no
dataset holds. Each subset trains its own model (``--set data.scales=[...]``); every model is evaluated on the test
set's unseen objects at the test scales (and, for reference, at the test file's own grid scales). Prints a table on
stderr and one JSON line on stdout.
"""

from __future__ import annotations

import json
import sys

from learning_run import parser, quiet_warp, run


def main(argv: list[str] | None = None) -> dict:
    p = parser()
    p.add_argument("--subsets", default="all;0,2,4,6,8,10,12,14;0,7,14",
                   help="training scale subsets, ';'-separated; 'all' for every scale")
    p.add_argument("--test-scales", default="0.5,3.5,6.5,9.5,13.5", help="unseen (fractional) scale indices")
    args = p.parse_args(argv)
    base, rows, keep = args.out_dir, {}, (args.throughput_grasps, args.overwrite)
    for subset in args.subsets.split(";"):
        tag = "all" if subset == "all" else subset.replace(",", "-")
        args.out_dir = f"{base}/s{tag}"
        sets = list(args.set)
        args.set = sets if subset == "all" else [*sets, f"data.scales=[{subset}]"]
        args.scale = args.test_scales
        unseen = run(args)
        args.scale, args.throughput_grasps, args.overwrite = None, 0, False
        grid = run(args)  # trained already: resumes at its last step, evaluates on the grid scales
        rows[subset] = {"unseen_scales": unseen, "grid_scales": grid}
        args.set, (args.throughput_grasps, args.overwrite) = sets, keep
        for name, r in rows[subset].items():
            for refine, e in r["evaluate"].items():
                o = e["overall"]
                print(f"train scales={subset:24s} test={name:13s} refine={refine:>3s} SR={o['sr']} d_G={o['d_g']:.4f}"
                      f" d_F={o['d_f']:.4f} d_IP={o['d_ip']:.4f}", file=sys.stderr)
    return {"study": "scale_generalisation", "test_scales": args.test_scales, "subsets": rows}


if __name__ == "__main__":
    quiet_warp()
    print(json.dumps(main(), sort_keys=True, default=str))
