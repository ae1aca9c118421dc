"""Agreement of two six-axis validations of the same grasps: ``python tools/compare_validation.py A.h5 B.h5``.

For example the CPU and a GPU validating copies of one dataset, or the full mesh and a decimated collider
(``--set six_axis.collider_max_faces=5000``). The two files must hold the same grasps (same ``q`` rows). Prints one
JSON line: grasps validated in both, success and functional-success rates of each, how many verdicts agree, and the
largest difference of the per-phase displacement and rotation.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def compare(path_a: str, path_b: str) -> dict:
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.errors import DatasetError

    fields = ["q", "validated", "valid_success", "valid_func_success", "valid_displacement", "valid_rotation"]
    a = GraspStore.open(path_a).read_grasps(fields)
    b = GraspStore.open(path_b).read_grasps(fields)
    if not np.array_equal(a["q"], b["q"]):
        raise DatasetError(f"{path_a} and {path_b} do not hold the same grasps (field /grasps/q differs): compare two "
                           "validations of copies of one dataset")
    both = a["validated"] & b["validated"]
    n = int(both.sum())
    if n == 0:
        raise DatasetError(f"{path_a} and {path_b}: no grasp is validated in both (run `adfg-warp validate` on each)")

    def rate(d, key):
        return round(float(d[key][both].mean()), 4)

    return {
        "a": path_a, "b": path_b, "validated_both": n,
        "success_a": rate(a, "valid_success"), "success_b": rate(b, "valid_success"),
        "func_success_a": rate(a, "valid_func_success"), "func_success_b": rate(b, "valid_func_success"),
        "success_agree": int((a["valid_success"] == b["valid_success"])[both].sum()),
        "func_success_agree": int((a["valid_func_success"] == b["valid_func_success"])[both].sum()),
        "max_abs_displacement_diff_m": round(float(np.abs(a["valid_displacement"]
                                                          - b["valid_displacement"])[both].max()), 6),
        "max_abs_rotation_diff_rad": round(float(np.abs(a["valid_rotation"] - b["valid_rotation"])[both].max()), 6),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", help="dataset validated one way")
    parser.add_argument("b", help="a copy of it validated another way")
    args = parser.parse_args(argv)
    from adfg_warp.errors import AdfgError

    try:
        print(json.dumps(compare(args.a, args.b)))
    except AdfgError as exc:
        print(f"compare_validation: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
