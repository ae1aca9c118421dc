"""Benchmark hand FK: Warp forward (+ surface points) and backward through wp.Tape, vs the torch FK reference.

    python tools/bench_fk.py --device cpu --grasps 4096 [--hand shadow] [--repeats 5]

Prints one JSON line with median wall times [ms] over ``--repeats`` warm runs. Not imported by the package.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import warp as wp


def _median_ms(fn, repeats: int, sync) -> float:
    fn()  # warm-up (compilation, allocation)
    sync()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        sync()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--grasps", type=int, default=4096)
    parser.add_argument("--hand", default="shadow")
    parser.add_argument("--points", default="surface", help="point set transformed after the link transforms")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-torch", action="store_true", help="skip the torch reference timing")
    args = parser.parse_args()

    wp.config.log_level = wp.LOG_WARNING
    wp.init()
    from adfg_warp.hands import layout
    from adfg_warp.hands.fk import HandFK
    from adfg_warp.hands.model import HandModel
    from adfg_warp.hands.spec import load_hand_spec

    spec = load_hand_spec(args.hand)
    model = HandModel.from_spec(spec, args.device, seed=args.seed)
    rng = np.random.default_rng(args.seed)
    joints = rng.uniform(model.host["joint_lower"], model.host["joint_upper"], size=(args.grasps, model.dof_count))
    q_np = layout.make_q(rng.normal(scale=0.1, size=(args.grasps, 3)), layout.random_rotations(args.grasps, args.seed),
                         joints)
    q = wp.array(q_np, device=args.device, requires_grad=True)
    fk = HandFK(model, args.grasps)
    point_count = model.point_count(args.points)
    seed_grad = wp.ones((args.grasps, point_count), dtype=wp.vec3, device=args.device)
    def sync():
        wp.synchronize_device(args.device)

    def forward():
        fk.forward(q)
        fk.points(args.points)

    def forward_backward():
        tape = wp.Tape()
        with tape:
            fk.forward(q)
            points, _ = fk.points(args.points)
        tape.backward(grads={points: seed_grad})
        tape.zero()

    result = {"hand": spec.name, "device": args.device, "grasps": args.grasps, "links": model.link_count,
              "points": point_count, "point_set": args.points, "repeats": args.repeats,
              "warp_forward_ms": round(_median_ms(forward, args.repeats, sync), 3),
              "warp_forward_backward_ms": round(_median_ms(forward_backward, args.repeats, sync), 3)}
    if not args.no_torch:
        import torch

        from adfg_warp.hands.torch_fk import TorchHandFK

        tdev = "cpu" if args.device == "cpu" else args.device
        tfk = TorchHandFK(model, device=tdev)
        qt = torch.as_tensor(q_np, device=tdev).requires_grad_(True)

        def torch_fb():
            pts, _ = tfk.points(args.points, *tfk(qt))
            pts.sum().backward()
            qt.grad = None

        tsync = (lambda: torch.cuda.synchronize()) if tdev.startswith("cuda") else (lambda: None)
        result["torch_forward_backward_ms"] = round(_median_ms(torch_fb, args.repeats, tsync), 3)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
