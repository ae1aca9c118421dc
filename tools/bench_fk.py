"""Benchmark hand FK: Warp forward (+ surface points) and backward through wp.Tape, vs the torch FK reference.

    python tools/bench_fk.py --device cpu --grasps 4096 [--hand shadow] [--repeats 5] [--count-ops]

Prints one JSON line with median wall times [ms] over ``--repeats`` warm runs, for the torch FK in both arithmetics
(``TorchHandFK``: link by link, and ``batched=True``). ``--count-ops``: per arithmetic, the operators one call
(FK + point set, forward; then backward of their sum) dispatches, all and without views (views launch no kernel:
the non-view count is about a GPU's kernel launches), and the autograd graph's nodes. Not imported by the package.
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


VIEW_OPS = frozenset({"view", "_unsafe_view", "_reshape_alias", "expand", "permute", "transpose", "t", "select",
                      "slice", "unsqueeze", "squeeze", "as_strided", "alias", "detach", "unbind", "split",
                      "split_with_sizes", "narrow"})
"""Dispatched operators that return views (no kernel)."""


def count_ops(tfk, q, point_set: str) -> dict:
    """Operators dispatched by one forward (FK + ``point_set``) and its backward, and the autograd graph's nodes."""
    from collections import Counter

    from torch.utils._python_dispatch import TorchDispatchMode

    class Count(TorchDispatchMode):
        def __init__(self):
            super().__init__()
            self.ops = Counter()

        def __torch_dispatch__(self, func, types, args=(), kwargs=None):
            self.ops[func.overloadpacket.__name__] += 1
            return func(*args, **(kwargs or {}))

    q = q.detach().clone().requires_grad_(True)
    with Count() as forward:
        points, _ = tfk.points(point_set, *tfk(q))
    seen, stack = set(), [points.grad_fn]
    while stack:
        node = stack.pop()
        if node is not None and node not in seen:
            seen.add(node)
            stack.extend(n for n, _ in node.next_functions)
    with Count() as backward:
        points.sum().backward()
    kernels = lambda c: sum(v for k, v in c.items() if k not in VIEW_OPS)  # noqa: E731
    return {"forward_ops": sum(forward.ops.values()), "forward_non_view_ops": kernels(forward.ops),
            "backward_ops": sum(backward.ops.values()), "backward_non_view_ops": kernels(backward.ops),
            "autograd_nodes": len(seen)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--grasps", type=int, default=4096)
    parser.add_argument("--hand", default="shadow")
    parser.add_argument("--points", default="surface", help="point set transformed after the link transforms")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-torch", action="store_true", help="skip the torch FK timings")
    parser.add_argument("--count-ops", action="store_true", help="count the torch FK's operators per call")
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
        tsync = (lambda: torch.cuda.synchronize()) if tdev.startswith("cuda") else (lambda: None)
        qt = torch.as_tensor(q_np, device=tdev).requires_grad_(True)
        for name, batched in (("torch", False), ("torch_batched", True)):
            tfk = TorchHandFK(model, device=tdev, batched=batched)

            def torch_fb(tfk=tfk):
                pts, _ = tfk.points(args.points, *tfk(qt))
                pts.sum().backward()
                qt.grad = None

            result[f"{name}_forward_backward_ms"] = round(_median_ms(torch_fb, args.repeats, tsync), 3)
            if args.count_ops:
                result[f"{name}_ops"] = count_ops(tfk, qt, args.points)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
