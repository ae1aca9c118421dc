"""Object scales: the per-category grid of absolute sizes (OBB largest extent [m]) every object is built at.

The grid is geometric (log-uniform spacing) from S_low to S_high, both included:
``size_i = S_low · (S_high / S_low)^(i / (count − 1))``. Geometric spacing keeps the *ratio* between neighbouring
scales constant; what makes a grasp hard is the hand-to-object size ratio (a robot hand is larger than a human
hand, so small objects are the hard case), and a constant ratio puts relatively more scales at the small end than
uniform spacing would (for drill: 0.150 → 0.158 m at the small end, 0.286 → 0.300 m at the large end). The grid
is deterministic and shared by every object of a category, so a scale index means the same size everywhere and
held-out-scale ablations can name indices.
"""

from __future__ import annotations

import numpy as np

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.objects.categories import load_category

SCALE_COUNT = 15
"""Scales per object (ScaleADFG)."""


def scale_sizes(category: str, count: int = SCALE_COUNT, *, spacing: str = "log") -> np.ndarray:
    """Absolute sizes [m] (OBB largest extent) of the ``count`` scales of ``category``, ascending, shape [count].

    ``spacing`` is ``"log"`` (geometric, the default; see the module docstring) or ``"uniform"`` (linear).
    """
    spec = load_category(category)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise AssetError(f"scale_sizes({category!r}, count={count!r}): count must be a positive integer")
    if count == 1:
        return np.array([float(np.sqrt(spec.scale_low * spec.scale_high))])
    t = np.linspace(0.0, 1.0, int(count))
    if spacing == "log":
        return spec.scale_low * (spec.scale_high / spec.scale_low) ** t
    if spacing == "uniform":
        return spec.scale_low + (spec.scale_high - spec.scale_low) * t
    raise AssetError(f"scale_sizes: spacing {spacing!r} is unknown; use 'log' or 'uniform'")


def scale_asset(asset: ObjectAsset, index: int, size: float) -> ObjectAsset:
    """``asset`` scaled to largest extent ``size`` [m], recording ``meta["scale_index"]`` and ``meta["scale_size"]``."""
    scaled = asset.scaled(float(size))
    meta = {**scaled.meta, "scale_index": int(index), "scale_size": float(size)}
    return ObjectAsset(name=scaled.name, category=scaled.category, vertices=scaled.vertices, faces=scaled.faces,
                       face_labels=scaled.face_labels, source=scaled.source, seed=scaled.seed, meta=meta)


def scaled_assets(asset: ObjectAsset, count: int = SCALE_COUNT, *, spacing: str = "log") -> list[ObjectAsset]:
    """The ``count`` scaled copies of ``asset`` on its category's grid (index order = ascending size)."""
    if asset.extent <= 0.0:
        raise AssetError(f"{asset.name}: zero extent; the mesh is empty or flat and cannot be scaled")
    return [scale_asset(asset, i, s) for i, s in enumerate(scale_sizes(asset.category, count, spacing=spacing))]
