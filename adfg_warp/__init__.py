"""adfg-warp: functional dexterous grasp datasets (ScaleADFG) on NVIDIA Warp kernels and Newton physics.

The Warp kernels live in the top-level ``kernels/`` directory of the repository and are installed as
``adfg_warp.kernels``. When the package runs from a plain source checkout (``PYTHONPATH=<repo>``), the alias is
set up here so that ``import adfg_warp.kernels`` works the same way in all three layouts (source, editable, wheel).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

__version__ = "0.1.0"


def _alias_source_dir(subpackage: str, directory: str) -> None:
    here = Path(__file__).resolve().parent
    name = f"{__name__}.{subpackage}"
    if (here / subpackage).is_dir() or name in sys.modules:
        return  # wheel install: the sub-package is inside adfg_warp/
    source = here.parent / directory
    init = source / "__init__.py"
    if not init.is_file():
        return
    spec = importlib.util.spec_from_file_location(name, init, submodule_search_locations=[str(source)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)


_alias_source_dir("kernels", "kernels")
