"""Benchmark of synthesis end to end, per optimization step by term, and against the PyTorch reference.

    python tools/bench_synth.py --device cuda:0 --grasps 16384            # the issue-8 measurement
    python tools/bench_synth.py --device cpu --grasps 16 --steps 20        # a quick CPU run

One run measures, on one device and one batch of ``--grasps`` grasps of one object (procedural ``--category``,
scale ``--scale-index``) with the ``--hand``:

1. **end to end**: ``run_synth`` (plan, hand and object build, init, ``--steps`` Adam steps, metrics, filters, HDF5
   write of every grasp) after a small warm-up run that pays Warp's kernel compilation → grasps/s;
2. **stages**: ``SynthContext.build``, ``initialize``, ``optimize`` (CUDA graph on CUDA), metrics + filter;
3. **one step by term** (profiling pass, eager launches, synchronised around each): FK, every loss term forward +
   backward on its own tape, the Adam update, the whole step eager and as a replayed CUDA graph;
4. **PyTorch reference** (tools/torch_reference.py) of the same seven terms, forward + backward, same batch and
   device, against the Warp terms (``GraspEnergy.evaluate`` + backward) → speedup;
5. optional ``--sweep B1,B2,..`` (graph step time and peak memory per batch size) and ``--faces-sweep L1,L2,..``
   (icosphere "drill" objects of 20·4^L faces) → ``--plot FILE.png``.

Prints a readable table and one JSON line (also written to ``--json-out``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import warp as wp  # noqa: E402

from adfg_warp.energy import TERM_NAMES  # noqa: E402

TERM_METHODS = {"func": "func_chamfer", "grasp": "grasp_chamfer", "fc+contact": "force_closure",
                "ip": "hand_part_penetration", "pen": "object_penetration", "sp": "self_penetration"}


def _sync(device):
    wp.synchronize_device(device)


def _timed(fn, device, repeat: int) -> float:
    """Mean seconds of ``fn()`` over ``repeat`` calls (device synchronised before and after)."""
    _sync(device)
    t0 = time.perf_counter()
    for _ in range(repeat):
        fn()
    _sync(device)
    return (time.perf_counter() - t0) / repeat


def _peak_bytes(device) -> int | None:
    d = wp.get_device(device)
    if not d.is_cuda or not wp.is_mempool_enabled(d):
        return None
    return int(wp.get_mempool_used_mem_high(d))


def _config(steps: int, unit: int, overrides: list[str]):
    from adfg_warp.synthesis.pipeline import load_synth_config

    return load_synth_config(None, [f"optimize.steps={steps}", f"batch.unit_grasps_cuda={unit}",
                                    f"batch.unit_grasps_cpu={unit}", *overrides])


def _asset(category: str, scale_index: int, seed: int = 0):
    from adfg_warp.objects.generators import generate
    from adfg_warp.objects.scales import scale_sizes

    base = generate(category, seed)
    return base.scaled(float(scale_sizes(category)[scale_index]))


def _sphere_asset(level: int, size: float):
    """An elongated icosphere of 20·4^level faces labelled like a drill (functional top, grasping bottom)."""
    import trimesh

    from adfg_warp.objects.asset import ObjectAsset, PartLabel

    m = trimesh.creation.icosphere(subdivisions=level, radius=0.5)
    v = np.asarray(m.vertices) * np.array([0.6, 0.4, 1.0]) * size
    f = np.asarray(m.faces, dtype=np.int64)
    z = v[f].mean(axis=1)[:, 2] / size
    lab = np.where(z > 0.3, PartLabel.FUNCTIONAL, np.where(z < 0.0, PartLabel.GRASP, PartLabel.OTHER))
    return ObjectAsset(f"sphere{level}", "drill", v, f, lab.astype(np.int8))


def initialize_chunked(ctx, obj, grasp_index, seed, chunk):
    """``initialize`` in chunks of ``chunk`` grasps (seed + chunk number), as ``run_synth`` does per work unit."""
    from adfg_warp.synthesis.init import initialize

    parts = [initialize(ctx, obj[s:s + chunk], grasp_index[s:s + chunk], seed + i)
             for i, s in enumerate(range(0, len(obj), chunk))]
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))


def _current_bytes(device) -> int | None:
    d = wp.get_device(device)
    if not d.is_cuda or not wp.is_mempool_enabled(d):
        return None
    return int(wp.get_mempool_used_mem_current(d))


def end_to_end(args, config) -> dict:
    """``run_synth`` of ``--grasps`` grasps (one work unit) into a temporary HDF5 file, after a warm-up run."""
    from adfg_warp.synthesis.pipeline import SynthRequest, run_synth

    def request(out, grasps, cfg):
        return SynthRequest(out=out, config=cfg, device=args.device, seed=args.seed, hand=args.hand,
                            categories=(args.category,), objects=1, scale_subset=(args.scale_index,), grasps=grasps,
                            keep_rejected=True, overwrite=True, progress=False)

    with tempfile.TemporaryDirectory() as tmp:
        warm = _config(2, 64, args.set)
        warm["optimize"].update({k: v for k, v in config["optimize"].items() if k == "cuda_graph"})
        run_synth(request(Path(tmp) / "warm.h5", min(64, args.grasps), warm))
        _sync(args.device)
        t0 = time.perf_counter()
        summary = run_synth(request(Path(tmp) / "bench.h5", args.grasps, config))
        _sync(args.device)
        wall = time.perf_counter() - t0
        size = (Path(tmp) / "bench.h5").stat().st_size
    return {"wall_s": round(wall, 3), "grasps": summary["grasps_run"],
            "grasps_per_s": round(summary["grasps_run"] / wall, 1),
            "compute_s": summary["compute_s"], "accepted": summary["accepted"], "pass_rate": summary["pass_rate"],
            "hdf5_bytes": size}


def _mixed_assets(count: int) -> list:
    """``count`` procedural objects as a real work unit holds them: categories in turn, seeds 0, 1, .., scale
    indices spread over the 15 scales."""
    from adfg_warp.objects.categories import CATEGORIES

    return [_asset(CATEGORIES[i % len(CATEGORIES)], (7 * i) % 15, seed=i // len(CATEGORIES)) for i in range(count)]


def grasp_objects(args, B: int) -> np.ndarray:
    """Each grasp's object: all 0, or with ``--mixed N`` N consecutive equal blocks (as a unit's entries)."""
    n = max(1, args.mixed)
    return np.minimum(np.arange(B) * n // max(B, 1), n - 1).astype(np.int32)


def build_context(args, config, asset=None):
    from adfg_warp.hands.model import HandModel
    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.synthesis.context import SynthContext

    spec = load_hand_spec(args.hand)
    hand = HandModel.from_spec(spec, args.device, seed=args.seed)
    if asset is not None:
        assets = [asset]
    elif args.mixed > 0:
        assets = _mixed_assets(args.mixed)
    else:
        assets = [_asset(args.category, args.scale_index)]
    return SynthContext.build(hand, spec, assets, config, args.device)


def stages(args, config) -> tuple[dict, object, np.ndarray, np.ndarray, np.ndarray]:
    """Seconds of each stage of one batch (context, init, optimize, metrics + filter)."""
    from adfg_warp.synthesis.optimize import optimize

    B, d = args.grasps, args.device
    out = {}
    t0 = time.perf_counter()
    ctx = build_context(args, config)
    _sync(d)
    out["context_s"] = time.perf_counter() - t0
    obj = grasp_objects(args, B)
    t0 = time.perf_counter()
    q0, finger, _ = initialize_chunked(ctx, obj, np.arange(B), args.seed, args.unit)
    _sync(d)
    out["init_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    q, energy, batch, finite = optimize(ctx, q0, obj, finger)
    _sync(d)
    out["optimize_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    energy.evaluate(batch, check=False)
    energy.energy.numpy()
    metrics = energy.metrics(batch)
    _sync(d)
    out["metrics_s"] = time.perf_counter() - t0
    out["final_energy_mean"] = float(np.mean(energy.total.numpy()))
    out["d_ip_median_mm"] = float(np.median(metrics["d_IP"]) * 1e3)
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in out.items()}, ctx, q0, obj, finger


def step_profile(args, ctx, q0, obj, finger) -> dict:
    """Milliseconds per step of FK, each term (forward + backward on its own tape), Adam, the whole step."""
    from adfg_warp.synthesis.optimize import AdamProgram, hand_batch

    d, R = args.device, args.repeat
    prog = AdamProgram(ctx, q0, obj, finger)
    prog.step(check=True)  # loads every module
    fk, energy = prog.fk, prog.energy
    ms = {}

    def fk_forward():
        fk.forward(prog.q)
        hand_batch(fk, prog.grasp_object, prog.grasp_finger)

    def fk_forward_backward():
        tape = wp.Tape()
        with tape:
            fk.forward(prog.q)
            b = hand_batch(fk, prog.grasp_object, prog.grasp_finger)
        grads = {a: a.grad for a in (b.surface_points, b.anchor_func, b.anchor_grasp, b.contact_points, b.link_X_world)}
        tape.backward(grads=grads)
        tape.zero()

    ms["fk_fwd"] = _timed(fk_forward, d, R)
    ms["fk_fwd_bwd"] = _timed(fk_forward_backward, d, R)
    fk.forward(prog.q)
    batch = hand_batch(fk, prog.grasp_object, prog.grasp_finger)
    seed_all = wp.ones(energy.energy.shape, dtype=float, device=d)
    for name, method in TERM_METHODS.items():
        def fwd(method=method):
            getattr(energy, method)(batch, energy.weights)

        def fwd_bwd(method=method):
            tape = wp.Tape()
            with tape:
                getattr(energy, method)(batch, energy.weights)
            tape.backward(grads={energy.energy: seed_all})
            tape.zero()

        ms[f"{name}_fwd"] = _timed(fwd, d, R)
        ms[f"{name}_fwd_bwd"] = _timed(fwd_bwd, d, R)

    def losses_fwd_bwd():
        tape = wp.Tape()
        with tape:
            total = energy.evaluate(batch, check=False)
        tape.backward(grads={total: prog.seed_grad})
        tape.zero()

    ms["losses_fwd_bwd"] = _timed(losses_fwd_bwd, d, R)

    ms["adam"] = _timed(prog.adam_update, d, R)
    prog.step_count.fill_(2)
    ms["step_eager"] = _timed(lambda: (prog.step(False), prog.step_count.fill_(2)), d, R)
    if wp.get_device(d).is_cuda:
        prog.capture()
        ms["step_graph"] = _timed(lambda: wp.capture_launch(prog.graph), d, R)
    return {k: round(1e3 * v, 3) for k, v in ms.items()}


def torch_reference(args, ctx, q0, obj, finger, warp_losses_ms: float) -> dict:
    """The PyTorch reference of the seven terms, forward + backward, on the same batch and device."""
    import torch
    import torch_reference as tr

    from adfg_warp.hands.fk import HandFK
    from adfg_warp.synthesis.optimize import hand_batch

    d = args.device
    tdev = torch.device("cuda", wp.get_device(d).ordinal) if wp.get_device(d).is_cuda else torch.device("cpu")
    torch.set_default_device(tdev)
    B = args.torch_grasps or args.grasps
    fk = HandFK(ctx.hand, B, requires_grad=False)
    fk.forward(wp.array(q0[:B], dtype=float, device=d))
    wb = hand_batch(fk, wp.array(obj[:B], dtype=wp.int32, device=d), wp.array(finger[:B], dtype=wp.int32, device=d))
    to = tr.TorchObjects.from_model(ctx.objects)
    for field in ("points", "com", "sdf_values", "sdf_origin", "sdf_cell"):
        setattr(to, field, getattr(to, field).to(tdev))
    for field in ("vertices", "faces", "func_sets", "grasp_sets"):
        setattr(to, field, [t.to(tdev) for t in getattr(to, field)])
    h = ctx.hand
    th = {"prim_link": h.prim_link.numpy(), "prim_type": h.prim_type.numpy(), "prim_X_link": h.prim_X_link.numpy(),
          "prim_size": h.prim_size.numpy(), "prim_pair": h.prim_pair.numpy(), "surface_link": h.surface_link.numpy(),
          "anchor_func_offsets": h.anchor_func_offsets.numpy()}
    th = {k: torch.as_tensor(np.asarray(v), device=tdev) for k, v in th.items()}
    for k in ("prim_link", "prim_type", "prim_pair", "surface_link", "anchor_func_offsets"):
        th[k] = th[k].long()
    th["prim_X_link"] = th["prim_X_link"].reshape(-1, 7).float()
    th["prim_pair"] = th["prim_pair"].reshape(-1, 2)
    host = {"surface_points": wb.surface_points, "link_X_world": wb.link_X_world, "anchor_func": wb.anchor_func,
            "anchor_grasp": wb.anchor_grasp, "contact_points": wb.contact_points}
    arrays = {k: np.asarray(v.numpy(), np.float32).reshape(B, v.shape[1], -1) for k, v in host.items()}
    arrays["grasp_object"] = obj[:B].astype(np.int64)
    arrays["grasp_finger"] = finger[:B].astype(np.int64)
    w = torch.tensor([ctx.loss.weights.of(t) for t in TERM_NAMES], device=tdev)

    def step():
        batch = {k: torch.tensor(v, device=tdev, requires_grad=k in host) for k, v in arrays.items()}
        terms = tr.energy_terms(to, th, batch)
        total = (torch.stack([terms[t] for t in TERM_NAMES], dim=1) * w).sum(1)
        total.sum().backward()
        return total

    if tdev.type == "cuda":
        torch.cuda.reset_peak_memory_stats(tdev)
    step()  # warm-up
    if tdev.type == "cuda":
        torch.cuda.synchronize(tdev)
    t0 = time.perf_counter()
    for _ in range(args.torch_steps):
        total = step()
    if tdev.type == "cuda":
        torch.cuda.synchronize(tdev)
    sec = (time.perf_counter() - t0) / args.torch_steps
    out = {"grasps": B, "ms_per_step": round(1e3 * sec, 2)}
    if tdev.type == "cuda":
        out["peak_bytes"] = int(torch.cuda.max_memory_allocated(tdev))
    # the Warp energy of the same batch, for a sanity check of the comparison
    from adfg_warp.energy import GraspEnergy

    energy = GraspEnergy(ctx.objects, ctx.geometry, B, weights=ctx.loss.weights, options=ctx.loss.options)
    warp_total = energy.evaluate(wb).numpy()
    ref = total.detach().cpu().numpy()
    out["median_rel_diff_total"] = float(np.median(np.abs(ref - warp_total) / np.maximum(np.abs(ref), 1e-6)))
    per_grasp_warp = warp_losses_ms / args.grasps
    out["speedup_losses"] = round((1e3 * sec / B) / per_grasp_warp, 1)
    torch.set_default_device("cpu")
    return out


def sweep(args, config, sizes: list[int], assets=None) -> list[dict]:
    """Graph step time, optimize-stage grasps/s at ``--steps`` and peak memory per batch size (or per asset)."""
    from adfg_warp.synthesis.optimize import AdamProgram, use_cuda_graph

    rows = []
    cases = [(B, None) for B in sizes] if assets is None else [(sizes[0], a) for a in assets]
    ctx_cache = None
    for B, asset in cases:
        if asset is not None or ctx_cache is None:
            ctx_cache = build_context(args, config, asset)
        ctx = ctx_cache
        obj = np.zeros(B, np.int32)
        q0, finger, _ = initialize_chunked(ctx, obj, np.arange(B), args.seed, args.unit)
        _sync(args.device)
        before = _current_bytes(args.device)
        prog = AdamProgram(ctx, q0, obj, finger)
        prog.step(check=True)
        graph = use_cuda_graph(args.device, config)
        if graph:
            prog.capture()
            sec = _timed(lambda p=prog: wp.capture_launch(p.graph), args.device, args.repeat)
        else:
            sec = _timed(lambda p=prog: p.step(False), args.device, args.repeat)
        row = {"grasps": B, "faces": int(len(ctx.assets[0].faces)), "ms_per_step": round(1e3 * sec, 3),
               "optimize_grasps_per_s": round(B / (sec * args.steps), 1), "peak_bytes": _peak_bytes(args.device)}
        if before is not None:
            row["optimize_bytes"] = _current_bytes(args.device) - before
            row["optimize_bytes_per_grasp"] = int(row["optimize_bytes"] / B)
        rows.append(row)
        print(f"  sweep {row}", flush=True)
        del prog
    return rows


def plot(path: Path, batch_rows: list[dict], face_rows: list[dict], device_name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [r for r in (batch_rows, face_rows) if r]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4), squeeze=False)
    for ax, rows, key, label in zip(axes[0], panels, ["grasps" if batch_rows else "faces", "faces"],
                                    ["batch size [grasps]" if batch_rows else "mesh faces", "mesh faces"]):
        x = [r[key] for r in rows]
        ax.plot(x, [r["optimize_grasps_per_s"] for r in rows], "o-")
        ax.set_xscale("log", base=2 if key == "grasps" else 10)
        ax.set_xlabel(label)
        ax.set_ylabel(f"grasps/s (optimize, {rows[0].get('steps', '')} steps)".replace(" , ", " "))
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"adfg-warp synthesis optimize stage, Shadow hand — {device_name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--grasps", type=int, default=64)
    ap.add_argument("--hand", default="shadow")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--category", default="drill")
    ap.add_argument("--scale-index", type=int, default=14)
    ap.add_argument("--mixed", type=int, default=0, metavar="N",
                    help="stages and step profile over N objects (categories in turn, spread scales) instead of one")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--unit", type=int, default=4096,
                    help="grasps per work unit (batch.unit_grasps_*) of the end-to-end run, and init chunk")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions of each timed launch group")
    ap.add_argument("--torch-steps", type=int, default=1)
    ap.add_argument("--torch-grasps", type=int, default=0, help="batch of the torch reference (0: --grasps)")
    ap.add_argument("--no-torch", action="store_true")
    ap.add_argument("--no-graph", action="store_true", help="eager launches instead of the CUDA graph (comparison)")
    ap.add_argument("--no-e2e", action="store_true", help="skip the end-to-end run_synth measurement")
    ap.add_argument("--sweep", default="", help="comma-separated batch sizes for the scaling sweep")
    ap.add_argument("--faces-sweep", default="", help="comma-separated icosphere levels for the faces sweep")
    ap.add_argument("--plot", default="", help="PNG path of the scaling plot")
    ap.add_argument("--json-out", default="")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="synth config override")
    args = ap.parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING
    wp.init()
    from adfg_warp.device import resolve_device

    args.device = resolve_device(args.device)
    dev = wp.get_device(args.device)
    name = dev.name if dev.is_cuda else "CPU"
    config = _config(args.steps, min(args.unit, args.grasps), args.set)
    if args.no_graph:
        config["optimize"]["cuda_graph"] = False
    out = {"device": args.device, "device_name": name, "hand": args.hand, "grasps": args.grasps, "steps": args.steps,
           "objects": max(1, args.mixed),
           "warp": wp.config.version, "date": time.strftime("%Y-%m-%d"),
           "cuda_graph": bool(dev.is_cuda and config["optimize"].get("cuda_graph", True))}
    if not args.no_e2e:
        out["end_to_end"] = end_to_end(args, config)
        print(f"end to end: {out['end_to_end']}", flush=True)
    st, ctx, q0, obj, finger = stages(args, config)
    out["stages"] = st
    out["peak_bytes"] = _peak_bytes(args.device)
    if out["peak_bytes"]:
        out["peak_bytes_per_grasp"] = int(out["peak_bytes"] / args.grasps)
    print(f"stages: {st}", flush=True)
    out["step_ms"] = step_profile(args, ctx, q0, obj, finger)
    print(f"step ms: {out['step_ms']}", flush=True)
    if not args.no_torch:
        out["torch"] = torch_reference(args, ctx, q0, obj, finger, out["step_ms"]["losses_fwd_bwd"])
        step_key = "step_graph" if "step_graph" in out["step_ms"] else "step_eager"
        tg = out["torch"]["grasps"]
        out["torch"]["speedup_full_step"] = round((out["torch"]["ms_per_step"] / tg)
                                                  / (out["step_ms"][step_key] / args.grasps), 1)
        print(f"torch: {out['torch']}", flush=True)
    sizes = [int(s) for s in args.sweep.split(",") if s]
    levels = [int(s) for s in args.faces_sweep.split(",") if s]
    if sizes:
        out["sweep_batch"] = sweep(args, config, sizes)
    if levels:
        size = float(ctx.assets[0].extent)
        out["sweep_faces"] = sweep(args, config, [args.grasps], [_sphere_asset(L, size) for L in levels])
    for rows in (out.get("sweep_batch", []), out.get("sweep_faces", [])):
        for r in rows:
            r["steps"] = args.steps
    if args.plot and (sizes or levels):
        plot(Path(args.plot), out.get("sweep_batch", []), out.get("sweep_faces", []), name)
    _print_table(out)
    line = json.dumps(out)
    print(line)
    if args.json_out:
        Path(args.json_out).write_text(line + "\n")
    return out


def _print_table(out: dict) -> None:
    print(f"\n== adfg-warp synthesis benchmark: {out['device_name']} ({out['device']}), hand {out['hand']}, "
          f"{out['grasps']} grasps, {out['steps']} steps, CUDA graph {out['cuda_graph']}")
    if "end_to_end" in out:
        e = out["end_to_end"]
        print(f"end to end (run_synth, HDF5 write): {e['wall_s']:.2f} s → {e['grasps_per_s']:.1f} grasps/s "
              f"(pass rate {e['pass_rate']})")
    st = out["stages"]
    print("stages [s]: " + ", ".join(f"{k} {v}" for k, v in st.items() if k.endswith("_s")))
    if out.get("peak_bytes"):
        print(f"peak Warp memory: {out['peak_bytes'] / 2**30:.2f} GiB "
              f"({out['peak_bytes_per_grasp'] / 1024:.1f} KiB/grasp)")
    print(f"{'per step':<22}{'ms':>10}")
    for k, v in out["step_ms"].items():
        print(f"  {k:<20}{v:>10.3f}")
    if "torch" in out:
        t = out["torch"]
        print(f"torch reference ({t['grasps']} grasps): {t['ms_per_step']:.1f} ms/step; speedup of the Warp losses "
              f"{t['speedup_losses']}×, of the whole Warp step {t['speedup_full_step']}×")


if __name__ == "__main__":
    main()
