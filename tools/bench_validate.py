"""Throughput of the six-axis test: ``python tools/bench_validate.py --device cpu --grasps 8``.

Validates ``--grasps`` grasps in one simulation per batch size of ``--worlds`` (default: the config's
``worlds_per_batch[_cuda]``), after a 1-grasp warm-up that pays Warp's kernel compilation. The grasps are perturbed
copies of a hand-made Allegro grasp of a 5 × 10 × 5 cm box, or with ``--data FILE.h5`` the accepted grasps of the
dataset's most common (object, scale) entry (tiled to ``--grasps``), e.g. Shadow grasps from ``adfg-warp synth``.
Prints one JSON line per batch size: wall time, grasps/s, seconds per grasp, ms per simulation step and the seconds
of the model build, the settle phase and the six push phases.

    python tools/bench_validate.py --device cuda:0 --grasps 2048 --worlds 64,512,2048 --data grasps.h5
    python tools/bench_validate.py --data grasps.h5 --grasps 8 --worlds 8 --probe 5 \
        --set six_axis.collider_max_faces=2000
    python tools/bench_validate.py --device cuda:0 --data grasps.h5 --grasps 4096 --worlds 4096 --profile 20 \
        --set six_axis.collider=sdf
    python tools/bench_validate.py --device cuda:0 --data grasps.h5 --grasps 32768 --worlds 4096 --end-to-end \
        --fresh --set six_axis.collider=sdf
    python tools/bench_validate.py --device cuda:0 --data grasps.h5 --grasps 4096 --worlds 4096 \
        --config configs/validation_fast.yaml --set six_axis.collider=sdf

``--build-profile OBJECTS`` profiles one simulation build at each ``--worlds`` over OBJECTS objects, then one
``Simulation.load`` of it with the next OBJECTS objects (the sdf collider's reuse), by part (solver set-up and its
``put_data``, world templates, ``replicate``, ``finalize``, collider and grids, ``notify_model_changed``, ...).

``--end-to-end`` validates every accepted grasp of ``--data`` (all its objects, tiled to ``--grasps``) with
``validate_grasps``, object set-up and model build included (the issue's end-to-end figure); ``--fresh`` runs it
again with a new simulation per batch and says whether the reused simulation gave the same results bit for bit.

``--profile STEPS`` times STEPS eager simulation steps after ``--profile-after`` steps of settling, per world count:
collide and solve apart (device synchronised), and on CUDA every kernel (Warp's ``wp.timing_begin`` /
``wp.timing_end``: calls and ms per step, summed by kernel name, largest first), to show what sets the floor.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def box_case(count: int, seed: int):
    """(spec, [asset], q [count], finger [count]): the perturbed Allegro box grasp."""
    import trimesh

    from adfg_warp.hands import layout
    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.objects.asset import ObjectAsset

    spec = load_hand_spec("allegro")
    mesh = trimesh.creation.box(extents=(0.05, 0.1, 0.05)).subdivide()
    labels = np.where(mesh.triangles_center[:, 0] > 0.024, 2, 1).astype(np.int8)
    asset = ObjectAsset("bench_box", "bench", np.asarray(mesh.vertices), np.asarray(mesh.faces), labels)
    rng = np.random.default_rng(seed)
    joints = np.array([0, 0.5, 0.5, 0.5] * 3 + [1.2, 0.3, 0.3, 0.3])
    q = np.tile(layout.make_q(np.array([[-0.045, 0.0, -0.04]]), np.eye(3)[None], joints[None]), (count, 1))
    q[:, layout.TRANSLATION] += rng.uniform(-0.005, 0.005, size=(count, 3))
    q[:, layout.joint_slice(spec.dof_count)] += rng.uniform(-0.1, 0.1, size=(count, spec.dof_count))
    return spec, [asset], q.astype(np.float32), np.full(count, -1, np.int64)


def data_case(path: str, count: int):
    """The accepted grasps of the dataset's most common (object, scale) entry, tiled to ``count``."""
    from adfg_warp.validation.commands import load_validation_inputs

    inputs = load_validation_inputs(path)
    if len(inputs.q) == 0:
        raise SystemExit(f"{path}: no accepted grasps to validate")
    top = np.bincount(inputs.grasp_object).argmax()
    rows = np.flatnonzero(inputs.grasp_object == top)
    pick = rows[np.arange(count) % len(rows)]
    return inputs.spec, [inputs.assets[top]], inputs.q[pick], inputs.grasp_finger[pick]


def mixed_case(path: str, count: int):
    """Every accepted grasp of the dataset (all its objects), tiled to ``count`` (0: each once; ``validate_grasps``
    sorts them by object, so a batch holds a run of objects, as ``adfg-warp validate`` of the file does)."""
    from adfg_warp.validation.commands import load_validation_inputs

    inputs = load_validation_inputs(path)
    if len(inputs.q) == 0:
        raise SystemExit(f"{path}: no accepted grasps to validate")
    pick = np.arange(count or len(inputs.q)) % len(inputs.q)
    return inputs.spec, inputs.assets, inputs.q[pick], inputs.grasp_object[pick], inputs.grasp_finger[pick]


def end_to_end(spec, assets, q, obj, finger, cfg, device: str, worlds: int, fresh: bool) -> dict:
    """``validate_grasps`` of all of ``q`` in simulations of ``worlds`` worlds, object set-up and model build
    included; with ``fresh`` again with one new simulation per batch (``reuse=False``), and whether the two agree
    bit for bit."""
    import dataclasses

    from adfg_warp.timing import StageTimes
    from adfg_warp.validation.six_axis import simulation_batches, validate_grasps

    run_cfg = dataclasses.replace(cfg, worlds_per_batch=worlds, worlds_per_batch_cuda=worlds)
    batches = simulation_batches(obj, run_cfg, device)
    out = {"grasps": len(q), "objects": int(len(np.unique(obj))), "worlds_per_simulation": worlds,
           "simulations": len(batches), "objects_per_simulation_max": max(len(np.unique(obj[c])) for c in batches)}
    results = {}
    for reuse in (True, False) if fresh else (True,):
        times = StageTimes(device)
        t0 = time.perf_counter()
        results[reuse] = validate_grasps(spec, assets, q, obj, run_cfg, device, grasp_finger=finger, times=times,
                                         reuse=reuse)
        seconds = time.perf_counter() - t0
        key = "reused" if reuse else "fresh"
        out[key] = {"seconds": round(seconds, 3), "grasps_per_s": round(len(q) / seconds, 3),
                    "timings_s": times.rounded(), "success_rate": float(results[reuse].success.mean())}
    if fresh:
        a, b = results[True].as_dict(), results[False].as_dict()
        out["reused_identical_to_fresh"] = all(np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f")
                                               for k in a)
    return out


BUILD_PARTS = {"solver": ("solver_mujoco.py", "__init__"), "solver_put_data": ("io.py", "put_data"),
               "world_templates": ("world.py", "world_template"), "replicate": ("builder.py", "replicate"),
               "finalize": ("builder.py", "finalize"), "collider": ("colliders.py", "make_collider"),
               "collider_grids": ("sdf_collider.py", "_fill_grids"), "object_bodies": ("world.py", "object_bodies"),
               "notify_model_changed": ("solver_mujoco.py", "notify_model_changed"),
               "reset_data": ("io.py", "reset_data"), "set_grasps": ("simulation.py", "_set_grasps")}
"""Functions whose cumulative time ``--build-profile`` reports: part name → (file name, function name)."""


def build_profile(spec, assets, q, obj, cfg, device: str, worlds: int, objects: int) -> dict:
    """cProfile of building one simulation of ``worlds`` worlds over the first ``objects`` objects of ``q`` (each
    object's grasps tiled), then of loading it with the next ``objects`` objects (``Simulation.load``, their
    ``object_bodies`` included): seconds in total and in each of :data:`BUILD_PARTS`. A warm-up build and load of 2
    worlds first (imports, module loads)."""
    import cProfile
    import pstats

    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.simulation import Simulation
    from adfg_warp.validation.world import functional_links, hand_stage, object_bodies, object_inputs

    hand = hand_arrays_from_spec(spec)
    hand_usd, links = hand_stage(hand, cfg), functional_links(spec, hand)
    ids = np.unique(obj)

    def batch(group):
        rows = np.concatenate([np.flatnonzero(obj == o) for o in group])
        pick = rows[np.arange(worlds) % len(rows)]
        pick = pick[np.argsort(obj[pick], kind="stable")]
        return [object_inputs(assets[o], cfg) for o in group], np.searchsorted(group, obj[pick]), q[pick]

    first, second = batch(ids[:objects]), batch(ids[objects:2 * objects] if len(ids) > objects else ids[:objects])
    warm = Simulation(hand, hand_usd, first[0][:1], np.zeros(2, np.int64), links, first[2][:2], cfg, device, None)
    warm.load(first[0][:1], np.zeros(2, np.int64), first[2][:2])

    def profiled(fn) -> dict:
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.runcall(fn)
        out = {"seconds": round(time.perf_counter() - t0, 3)}
        stats = pstats.Stats(prof).stats
        for part, (file, func) in BUILD_PARTS.items():
            cum = sum(v[3] for (f, _, name), v in stats.items() if f.endswith("/" + file) and name == func)
            if cum:
                out[part] = round(cum, 3)
        return out

    sim = []
    build = profiled(lambda: sim.append(Simulation(hand, hand_usd, first[0], first[1], links, first[2], cfg, device,
                                                   None)))
    load = profiled(lambda: sim[0].load(second[0], second[1], second[2],
                                        bodies=object_bodies([o.stage for o in second[0]], cfg, device)))
    return {"worlds": worlds, "objects": objects, "build": build, "load": load}


def solver_iterations(sim, steps: int, cap: int) -> dict:
    """Newton solver iterations MuJoCo Warp ran per world over ``steps`` more steps of ``sim`` (read after each step):
    mean, 99th percentile and largest per world-step, the share of world-steps that ended at the ``cap``
    (``six_axis.solver_iterations``: not converged) and the share of steps in which at least one world did. The solver
    loops until every world of the simulation has converged, so a step costs the iterations of its slowest world."""
    niter = np.empty((steps, len(sim.padding)), np.int64)
    for i in range(steps):
        sim._step(False)
        niter[i] = sim.solver.mjw_data.solver_niter.numpy()
    niter = niter[:, ~sim.padding]  # padding worlds (no grasp) are not part of the test
    return {"mean": round(float(niter.mean()), 2), "p99": int(np.percentile(niter, 99)), "max": int(niter.max()),
            "at_cap_share": round(float((niter >= cap).mean()), 4),
            "steps_with_a_world_at_cap": round(float((niter >= cap).any(axis=1).mean()), 4),
            "slowest_world_mean": round(float(niter.max(axis=1).mean()), 2)}


def kernel_profile(spec, asset, q, cfg, device: str, steps: int, after: int) -> dict:
    """Per-step time of one simulation of ``q`` (one world each) on ``asset``: ``after`` steps of settling, then
    ``steps`` eager steps, ``steps`` collides of the last state (solve = step − collide), ``steps`` more steps read
    for the solver's iterations (:func:`solver_iterations`), then (CUDA) ``steps`` more steps under Warp's kernel
    timing."""
    import warp as wp

    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.simulation import Simulation
    from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

    hand = hand_arrays_from_spec(spec)
    t0 = time.perf_counter()
    sim = Simulation(hand, hand_stage(hand, cfg), [object_inputs(asset, cfg)], np.zeros(len(q), np.int64),
                     functional_links(spec, hand), q, cfg, device, None)
    build = time.perf_counter() - t0
    sim.advance(max(1, after), None)

    def per_step(fn) -> float:  # ms per call, device synchronised
        wp.synchronize_device(device)
        t = time.perf_counter()
        for _ in range(steps):
            fn()
        wp.synchronize_device(device)
        return 1e3 * (time.perf_counter() - t) / steps

    step_ms = per_step(lambda: sim._step(False))  # eager: collide + solve + state copy
    collide_ms = per_step(lambda: sim.collider.collide(sim.state_0))  # the same state again: same contacts
    out = {"worlds": len(q), "collider": sim.collider.name, "build_s": round(build, 3),
           "step_ms": round(step_ms, 3), "collide_ms_per_step": round(collide_ms, 3),
           "solve_ms_per_step": round(step_ms - collide_ms, 3), **sim.collider.load(),
           "solver_iterations": solver_iterations(sim, steps, cfg.solver_iterations), "kernels": None}
    if wp.get_device(device).is_cuda:
        wp.timing_begin(cuda_filter=wp.TIMING_KERNEL | wp.TIMING_MEMCPY | wp.TIMING_MEMSET)
        for _ in range(steps):
            sim._step(False)
        results = wp.timing_end()
        table: dict[str, list[float]] = {}
        for r in results:
            entry = table.setdefault(r.name, [0, 0.0])
            entry[0] += 1
            entry[1] += r.elapsed
        rows = sorted(table.items(), key=lambda kv: -kv[1][1])
        out["kernel_ms_per_step"] = round(sum(v[1] for v in table.values()) / steps, 3)
        out["kernels"] = [{"name": name, "calls_per_step": round(c / steps, 2), "ms_per_step": round(ms / steps, 4)}
                          for name, (c, ms) in rows]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--grasps", type=int, default=8)
    parser.add_argument("--worlds", default="", help="comma-separated worlds per simulation (default: config)")
    parser.add_argument("--data", default=None, metavar="FILE.h5", help="grasps from a dataset instead of the box")
    parser.add_argument("--probe", type=int, default=0, metavar="STEPS",
                        help="instead: contact_probe (triangle pairs, contacts, collide/solve ms) at each --worlds")
    parser.add_argument("--profile", type=int, default=0, metavar="STEPS",
                        help="instead: per-step collide/solve time and (CUDA) per-kernel time at each --worlds")
    parser.add_argument("--profile-after", type=int, default=50, metavar="STEPS",
                        help="settling steps before --profile starts timing (the fingers reach the object)")
    parser.add_argument("--end-to-end", action="store_true",
                        help="instead: validate_grasps of every accepted grasp of --data (mixed objects), tiled to "
                             "--grasps, in simulations of --worlds worlds, object set-up and model build included")
    parser.add_argument("--fresh", action="store_true",
                        help="with --end-to-end: also run with a new simulation per batch (no reuse) and compare")
    parser.add_argument("--build-profile", type=int, default=0, metavar="OBJECTS",
                        help="instead: cProfile of one simulation build of --worlds worlds over OBJECTS objects of "
                             "--data and of one Simulation.load with the next OBJECTS objects, by part")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--config", default=None, metavar="FILE.yaml",
                        help="validation config layered over the defaults (before --set), e.g. "
                             "configs/validation_fast.yaml")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--quiet", action="store_true",
                        help="hide Warp's module load/compile lines (shown by default: a run cut off by a time limit "
                             "then still tells how far compilation got)")
    args = parser.parse_args(argv)

    import dataclasses

    import warp as wp

    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.timing import StageTimes
    from adfg_warp.validation.six_axis import SixAxisConfig, contact_probe, validate_grasps

    if args.quiet:
        wp.config.log_level = wp.LOG_WARNING
    device = resolve_device(args.device)
    cfg = SixAxisConfig.from_dict(load_stage_config("validation", args.config, args.overrides)["six_axis"])
    name = wp.get_device(device).name if wp.get_device(device).is_cuda else "CPU"
    worlds = [int(w) for w in args.worlds.split(",") if w] or [cfg.batch_size(device)]
    if args.end_to_end or args.build_profile:
        if not args.data:
            raise SystemExit("--end-to-end and --build-profile need --data FILE.h5 (its accepted grasps, all objects)")
        spec, assets, q, obj, finger = mixed_case(args.data, 0 if args.build_profile else args.grasps)
        if args.build_profile:
            for w in worlds:
                prof = build_profile(spec, assets, q, obj, cfg, device, w, args.build_profile)
                print(json.dumps({"device": device, "device_name": name, "hand": spec.name, "case": args.data,
                                  "collider": cfg.collider, **prof}), flush=True)
            return 0
        t0 = time.perf_counter()
        validate_grasps(spec, assets, q[:1], obj[:1], cfg, device, grasp_finger=finger[:1])
        warmup = time.perf_counter() - t0
        for w in worlds:
            print(json.dumps({"device": device, "device_name": name, "hand": spec.name, "case": args.data,
                              "collider": cfg.collider, "steps": cfg.test_steps, "warmup_seconds": round(warmup, 3),
                              **end_to_end(spec, assets, q, obj, finger, cfg, device, w, args.fresh)}), flush=True)
        return 0
    spec, assets, q, finger = data_case(args.data, args.grasps) if args.data else box_case(args.grasps, args.seed)
    obj = np.zeros(len(q), dtype=np.int64)
    if args.probe:
        for w in worlds:
            probe = contact_probe(spec, assets[0], q[:w], cfg, device, steps=args.probe)
            print(json.dumps({"device": device, "device_name": name, "hand": spec.name, "case": args.data or "box",
                              **probe}), flush=True)
        return 0
    if args.profile:
        for w in worlds:
            prof = kernel_profile(spec, assets[0], q[:w], cfg, device, args.profile, args.profile_after)
            print(json.dumps({"device": device, "device_name": name, "hand": spec.name, "case": args.data or "box",
                              **prof}), flush=True)
        return 0
    t0 = time.perf_counter()
    validate_grasps(spec, assets, q[:1], obj[:1], cfg, device, grasp_finger=finger[:1])
    warmup = time.perf_counter() - t0
    print(f"warm-up (1 grasp; loads or compiles every module): {warmup:.1f} s", file=sys.stderr, flush=True)
    steps = cfg.test_steps
    for w in worlds:
        run_cfg = dataclasses.replace(cfg, worlds_per_batch=w, worlds_per_batch_cuda=w)
        n = min(len(q), max(w, 1)) if args.worlds else len(q)
        w = run_cfg.batch_size(device)  # what the triangle-pair budget allows (deterministic contacts)
        times = StageTimes(device)
        t0 = time.perf_counter()
        result = validate_grasps(spec, assets, q[:n], obj[:n], run_cfg, device, grasp_finger=finger[:n], times=times)
        seconds = time.perf_counter() - t0
        sims = -(-n // w)
        print(json.dumps({"device": device, "device_name": name, "hand": spec.name, "case": args.data or "box",
                          "grasps": n, "worlds_per_simulation": min(w, n), "cuda_graph": cfg.cuda_graph,
                          "collider": cfg.collider, "stop_decided": cfg.stop_decided,
                          "seconds": round(seconds, 3), "grasps_per_s": round(n / seconds, 4),
                          "seconds_per_grasp": round(seconds / n, 5), "steps": steps,
                          "ms_per_step": round(1000 * (times.seconds["settle"] + times.seconds["push"])
                                               / (steps * sims), 3),
                          "warmup_seconds": round(warmup, 3), "timings_s": times.rounded(),
                          "success_rate": float(result.success.mean()),
                          "func_success_rate": float(result.func_success.mean()),
                          "contact_overflow": int(result.contact_overflow.sum())}), flush=True)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
