"""Write (or check) the bit-exactness reference of ``tests/test_reference.py``: a small CPU synthesis with fixed
seeds (Shadow: every category at two scales, Allegro: two categories at one scale, rejected grasps kept) and the
six-axis validation of a few of its grasps, stored as one ``.npz`` of every ``/grasps`` field plus a SHA-256 of
every ``/objects`` field.

    python tools/make_reference.py tests/data/reference.npz      # write the reference (only when results change
                                                                  # on purpose; say why in the commit)

The commands live here once; the test imports :data:`RUNS` and :func:`snapshot` and compares a fresh run with the
stored file field by field. Refactors must leave it bit-identical.
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

RUNS = {
    "shadow": [
        ["synth", "--device", "cpu", "--category", "all", "--objects", "1", "--scales", "15",
         "--scale-subset", "0,14", "--grasps", "2", "--seed", "11", "--keep-rejected", "--no-progress"],
        ["validate", "--device", "cpu", "--all", "--limit", "3", "--set", "six_axis.settle_time=0.1",
         "--set", "six_axis.phase_time=0.04"],
    ],
    "allegro": [
        ["synth", "--device", "cpu", "--hand", "allegro", "--category", "drill,stapler", "--objects", "1",
         "--scales", "15", "--scale-subset", "3", "--grasps", "3", "--seed", "5", "--keep-rejected",
         "--no-progress"],
    ],
}
"""Per dataset, the ``adfg-warp`` commands that make it (``--out`` / the file argument are added)."""

_UNSTABLE_ATTRS = {"created", "git_rev"}


def run_commands(workdir: Path) -> dict[str, Path]:
    """Run :data:`RUNS` in ``workdir``; return the dataset paths."""
    out = {}
    for name, commands in RUNS.items():
        path = workdir / f"{name}.h5"
        for args in commands:
            cmd = [sys.executable, "-m", "adfg_warp.cli", *args]
            cmd += ["--out", str(path)] if args[0] == "synth" else [str(path)]
            subprocess.run(cmd, check=True, capture_output=True, text=True)
        out[name] = path
    return out


def snapshot(paths: dict[str, Path]) -> dict[str, np.ndarray]:
    """Every ``/grasps`` array, a SHA-256 of every ``/objects`` array and the stable root attributes, flat."""
    import h5py

    flat: dict[str, np.ndarray] = {}
    for name, path in paths.items():
        with h5py.File(path, "r") as f:
            for key, ds in f["grasps"].items():
                flat[f"{name}/grasps/{key}"] = ds[()]
            for key, ds in f["objects"].items():
                digest = hashlib.sha256(np.ascontiguousarray(ds[()]).tobytes()).hexdigest()
                flat[f"{name}/objects/{key}"] = np.array(digest)
            for key, value in f.attrs.items():
                if key not in _UNSTABLE_ATTRS:
                    flat[f"{name}/attrs/{key}"] = np.asarray(value)
    return flat


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        flat = snapshot(run_commands(Path(tmp)))
    np.savez_compressed(argv[0], **flat)
    print(f"{argv[0]}: {len(flat)} arrays")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
