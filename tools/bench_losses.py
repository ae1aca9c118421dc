"""Benchmark: forward + backward of all grasp loss terms, Warp kernels vs the plain-PyTorch reference.

    python tools/bench_losses.py --device cpu --grasps 256

Shadow-like sizes by default: 1,024 hand surface points on 20 links, 20 capsules, 2 functional fingers × 8
anchors + 64 grasp anchors, 32 contact candidates; one object mesh of ~20k faces with 2,048 surface samples.
Prints ms/step and grasp-steps/s for each implementation and one JSON line.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
import trimesh
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parent))
import torch_reference as tr  # noqa: E402
from adfg_warp.kernels.enums import PrimType  # noqa: E402

from adfg_warp.energy import TERM_NAMES, GraspEnergy, HandBatch, HandGeometry, LossWeights  # noqa: E402
from adfg_warp.objects.asset import ObjectAsset, PartLabel  # noqa: E402
from adfg_warp.objects.model import ObjectModel  # noqa: E402


def make_object(subdivisions: int) -> ObjectAsset:
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.05)
    v = np.asarray(m.vertices) * np.array([1.0, 0.6, 1.6])  # an elongated "bottle"
    f = np.asarray(m.faces, dtype=np.int64)
    c = v[f].mean(axis=1)
    lab = np.where(c[:, 2] > 0.05, PartLabel.FUNCTIONAL, np.where(c[:, 2] < 0.02, PartLabel.GRASP, PartLabel.OTHER))
    return ObjectAsset("bench", "bench", v, f, lab.astype(np.int8))


def make_hand(args, device):
    L = args.links
    rng = np.random.default_rng(1)
    X = np.zeros((L, 7))
    X[:, 6] = 1.0
    pairs = [(i, j) for i in range(L) for j in range(i + 2, L)]
    return HandGeometry.from_arrays(
        link_count=L, prim_link=np.arange(L), prim_type=np.full(L, PrimType.CAPSULE, np.int32), prim_X_link=X,
        prim_size=np.tile([0.009, 0.015, 0.0], (L, 1)) * rng.uniform(0.8, 1.2, size=(L, 1)),
        prim_pair=np.array(pairs), surface_link=np.arange(args.surface) % L,
        anchor_func_offsets=np.arange(0, 2 * args.func_anchors + 1, args.func_anchors),
        anchor_grasp_count=args.anchors, contact_count=args.contacts, device=device)


def make_batch(args, hand: HandGeometry, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    B, L = args.grasps, args.links
    link = np.zeros((B, L, 7))
    link[..., :3] = rng.uniform(-0.07, 0.07, size=(B, L, 3))
    q = rng.normal(size=(B, L, 4))
    link[..., 3:] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    surf_link = np.arange(args.surface) % L
    near = lambda n: rng.uniform(-0.08, 0.08, size=(B, n, 3))  # noqa: E731
    return {
        "grasp_object": np.zeros(B, np.int32),
        "surface_points": link[:, surf_link, :3] + rng.normal(0, 0.01, size=(B, args.surface, 3)),
        "link_X_world": link,
        "anchor_func": near(2 * args.func_anchors),
        "anchor_grasp": near(args.anchors),
        "contact_points": near(args.contacts),
        "grasp_finger": (np.arange(B) % 2).astype(np.int32),
    }


def bench_warp(objs, hand, arrays, device, steps):
    kinds = {"surface_points": wp.vec3, "link_X_world": wp.transform, "anchor_func": wp.vec3,
             "anchor_grasp": wp.vec3, "contact_points": wp.vec3}
    batch = HandBatch(**{k: wp.array(v.astype(np.float32 if k in kinds else np.int32), dtype=kinds.get(k, wp.int32),
                                     device=device, requires_grad=k in kinds) for k, v in arrays.items()})
    energy = GraspEnergy(objs, hand, len(arrays["grasp_object"]), weights=LossWeights())
    seed = wp.ones(len(arrays["grasp_object"]), dtype=float, device=device)

    def step(check):
        tape = wp.Tape()
        with tape:
            total = energy.evaluate(batch, check=check)
        tape.backward(grads={total: seed})
        tape.zero()

    step(True)  # compile + warm-up
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    for _ in range(steps):
        step(False)
    wp.synchronize_device(device)
    return (time.perf_counter() - t0) / steps, energy.total.numpy().copy()


def bench_torch(objs, hand_arrays, arrays, steps):
    to = tr.TorchObjects.from_model(objs)
    names = ("surface_points", "link_X_world", "anchor_func", "anchor_grasp", "contact_points")
    w = torch.tensor([LossWeights().of(t) for t in TERM_NAMES])
    total = None
    t0 = time.perf_counter()
    for _ in range(steps):
        batch = {k: torch.tensor(v, dtype=torch.float32, requires_grad=k in names) if k in names else torch.tensor(v)
                 for k, v in arrays.items()}
        terms = tr.energy_terms(to, hand_arrays, batch)
        total = (torch.stack([terms[t] for t in TERM_NAMES], dim=1) * w).sum(1)
        total.sum().backward()
    return (time.perf_counter() - t0) / steps, total.detach().numpy()


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--grasps", type=int, default=256)
    ap.add_argument("--surface", type=int, default=1024)
    ap.add_argument("--links", type=int, default=20)
    ap.add_argument("--object-points", type=int, default=2048)
    ap.add_argument("--func-anchors", type=int, default=8, help="anchors per functional finger (2 fingers)")
    ap.add_argument("--anchors", type=int, default=64, help="grasp anchors")
    ap.add_argument("--contacts", type=int, default=32)
    ap.add_argument("--subdivisions", type=int, default=5, help="icosphere level: 5 → 20,480 faces")
    ap.add_argument("--sdf-res", type=int, default=64)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--torch-steps", type=int, default=1)
    ap.add_argument("--no-torch", action="store_true")
    args = ap.parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING
    wp.init()
    asset = make_object(args.subdivisions)
    t0 = time.perf_counter()
    objs = ObjectModel.build([asset], args.device, point_count=args.object_points, sdf_res=args.sdf_res)
    wp.synchronize_device(args.device)
    build_s = time.perf_counter() - t0
    hand = make_hand(args, args.device)
    arrays = make_batch(args, hand)
    warp_s, warp_total = bench_warp(objs, hand, arrays, args.device, args.steps)
    out = {"device": args.device, "grasps": args.grasps, "faces": int(len(asset.faces)), "sdf_res": args.sdf_res,
           "object_build_s": round(build_s, 3), "warp_ms_per_step": round(1e3 * warp_s, 2),
           "warp_grasp_steps_per_s": round(args.grasps / warp_s, 1)}
    print(f"object build ({len(asset.faces)} faces, {args.sdf_res}^3 grid): {build_s:.2f} s")
    print(f"warp : {1e3 * warp_s:9.2f} ms/step  {args.grasps / warp_s:10.1f} grasp-steps/s")
    if not args.no_torch:
        L = args.links
        th = {"prim_link": torch.as_tensor(hand.prim_link.numpy()).long(),
              "prim_type": torch.as_tensor(hand.prim_type.numpy()).long(),
              "prim_X_link": torch.as_tensor(hand.prim_X_link.numpy()),
              "prim_size": torch.as_tensor(hand.prim_size.numpy()),
              "prim_pair": torch.tensor([(i, j) for i in range(L) for j in range(i + 2, L)]),
              "surface_link": torch.arange(args.surface) % L,
              "anchor_func_offsets": torch.as_tensor(hand.anchor_func_offsets.numpy())}
        torch_s, torch_total = bench_torch(objs, th, arrays, args.torch_steps)
        rel = float(np.max(np.abs(torch_total - warp_total) / np.maximum(np.abs(torch_total), 1e-6)))
        print(f"torch: {1e3 * torch_s:9.2f} ms/step  {args.grasps / torch_s:10.1f} grasp-steps/s  "
              f"(max rel. diff of total energy vs warp {rel:.1e})")
        out.update(torch_ms_per_step=round(1e3 * torch_s, 2), torch_grasp_steps_per_s=round(args.grasps / torch_s, 1),
                   speedup=round(torch_s / warp_s, 2), max_rel_diff=rel)
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
