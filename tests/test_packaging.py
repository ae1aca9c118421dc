"""The wheel carries every sub-package, the kernels (as adfg_warp.kernels) and the packaged configs."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _expected_members() -> set[str]:
    members = set()
    for path in (ROOT / "adfg_warp").rglob("*.py"):
        members.add(path.relative_to(ROOT).as_posix())
    for path in (ROOT / "kernels").rglob("*.py"):
        members.add("adfg_warp/kernels/" + path.relative_to(ROOT / "kernels").as_posix())
    for path in (ROOT / "configs").rglob("*.yaml"):
        members.add("adfg_warp/configs/" + path.relative_to(ROOT / "configs").as_posix())
    for path in (ROOT / "usd_assets").rglob("*.usda"):
        members.add("adfg_warp/usd_assets/" + path.relative_to(ROOT / "usd_assets").as_posix())
    return {m for m in members if "__pycache__" not in m}


def test_wheel_contains_kernels_and_configs(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w",
                          str(tmp_path), str(ROOT)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    (wheel,) = tmp_path.glob("adfg_warp-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = _expected_members() - names
    assert not missing, ("not in the wheel (add the sub-package to pyproject.toml [tool.setuptools] packages): "
                         f"{sorted(missing)}")
    # Installed from the wheel (not the checkout), adfg_warp.kernels resolves inside the installed package.
    target = tmp_path / "site"
    out = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--target", str(target), str(wheel)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    code = "import adfg_warp.kernels as k, adfg_warp.config as c; print(k.__file__); print(c.config_path())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr[-2000:]
    kernels_file, config_root = out.stdout.split()
    assert Path(kernels_file).resolve().is_relative_to(target.resolve())
    assert Path(config_root).resolve().is_relative_to(target.resolve())


def test_kernels_import_as_subpackage():
    import adfg_warp.kernels as k

    assert Path(k.__file__).resolve().parent == ROOT / "kernels"
