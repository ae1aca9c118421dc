"""Compile, on a machine without a GPU, the CUDA kernels a GPU run will need: ``python tools/aot_cache.py``.

A fresh GPU machine compiles every Warp module on first use; for the six-axis test (Newton's collision pipeline and
mujoco_warp) that took more than 215 s on an H100 (docs/performance.md), most of it NVRTC on the host CPU. NVRTC also
runs without a GPU, so this script compiles the same modules here, ahead of time, into a kernel cache that travels
with the working tree:

1. It runs small CPU versions of the GPU workloads in this process, so that every module they launch is created and
   loaded: a 1-grasp six-axis test (``tools/bench_validate.py``), a small ``adfg-warp synth`` and
   ``tools/bench_synth.py --mixed``. Modules that Newton and mujoco_warp generate per model are created here too.
2. It compiles each loaded module with ``wp.compile_aot_module`` for every ``--arch`` as CUBIN. It uses the module's
   CUDA options (block size 256, not the CPU launch's 1), so the cache names are the ones a CUDA load looks up.
3. It deletes the CPU objects and the sources, keeping ``*.cubin`` and ``*.meta``.

Then carry the folder and point Warp at it:
``run(carry=[".warpcache"], command="export WARP_CACHE_PATH=$PWD/.warpcache && ...")``.
Warp prints ``(cached)`` after a module it found and ``(compiled)`` after one it had to build.
Checked on an H100 (session 4, docs/performance.md): modules were found here (``(cached)``), but 24 had to be
compiled on the device (126 s in all, 97 s of it Newton's ``mesh_triangle_contacts_to_reducer_kernel``): variants
that Newton and mujoco_warp specialise for a CUDA device or the Shadow model's sizes, which a CPU run does not create
with the same hashes. ``RETURN_CACHE=1 bash tools/gpu_bench.sh`` brings them back; keep the returned folder as
``.warpcache``. With it, the 1-grasp validation warm-up took 15 s there.
CUBIN is what Warp 1.19 picks when the driver's CUDA version is older than its NVRTC's (driver 580 = CUDA 13.0 <
13.4 on the device machines). With a newer driver Warp picks PTX and ignores these files.

    python tools/aot_cache.py                       # → .warpcache (sm_90: H100 and H200)
    python tools/aot_cache.py --out /tmp/kc --arch 90 --arch 100
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _warm_up(workdir: Path) -> None:
    """Create and load (on the CPU) every module the GPU workloads launch."""
    sys.path.insert(0, str(REPO / "tools"))
    import bench_synth
    import bench_validate

    from adfg_warp import cli

    short = ["--set", "six_axis.settle_time=0.01", "--set", "six_axis.phase_time=0.01", "--quiet"]
    bench_validate.main(["--grasps", "1", "--worlds", "1", *short])
    bench_validate.main(["--grasps", "1", "--worlds", "1", "--set", "six_axis.collider=sdf", *short])
    if cli.main(["synth", "--device", "cpu", "--category", "drill", "--objects", "1", "--scales", "1",
                 "--grasps", "4", "--keep-rejected", "--out", str(workdir / "aot.h5"), "--overwrite", "--no-progress",
                 "--preview", str(workdir / "aot.png")]) != 0:
        raise SystemExit("aot_cache: the warm-up synth failed (see above)")
    bench_synth.main(["--device", "cpu", "--grasps", "8", "--steps", "2", "--repeat", "1", "--mixed", "2",
                      "--no-torch", "--no-e2e"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / ".warpcache"), help="kernel cache folder (WARP_CACHE_PATH there)")
    parser.add_argument("--arch", type=int, action="append", default=None,
                        help="CUDA architecture(s) to compile for (default: 90, Hopper: H100 and H200)")
    args = parser.parse_args(argv)
    arches = args.arch or [90]
    os.environ["WARP_CACHE_PATH"] = str(Path(args.out).resolve())

    import warp as wp

    wp.config.quiet = True
    wp.init()
    from warp._src import context as warp_context

    with tempfile.TemporaryDirectory() as tmp:
        _warm_up(Path(tmp))
    modules = [m for m in warp_context.user_modules.values() if m.kernels and m.execs]  # the ones loaded above
    print(f"aot_cache: {len(modules)} modules for sm {', '.join(map(str, arches))} → {wp.config.kernel_cache_dir}",
          flush=True)
    t0 = time.perf_counter()
    for module in modules:
        t1 = time.perf_counter()
        wp.compile_aot_module(module, arch=arches, use_ptx=False)
        print(f"  {module.name}: {time.perf_counter() - t1:.1f} s", flush=True)
    cache = Path(wp.config.kernel_cache_dir)
    removed = 0
    for path in cache.rglob("*"):
        if path.is_file() and path.suffix in (".o", ".cpp", ".cu"):
            path.unlink()
            removed += 1
    for path in sorted(cache.rglob("*"), reverse=True):
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()
    size = sum(p.stat().st_size for p in cache.rglob("*") if p.is_file())
    cubins = len(list(cache.rglob("*.cubin")))
    print(f"aot_cache: {cubins} CUBIN files, {size / 2**20:.1f} MiB, compiled in {time.perf_counter() - t0:.0f} s "
          f"({removed} CPU objects and sources removed)", flush=True)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
