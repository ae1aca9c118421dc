"""Contact sheet: thumbnails of many assets in one PNG, faces coloured by part label (headless matplotlib)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.frame import face_areas_normals

LABEL_COLOURS: dict[int, tuple[float, float, float]] = {
    int(PartLabel.OTHER): (0.62, 0.62, 0.64),
    int(PartLabel.GRASP): (0.25, 0.47, 0.85),
    int(PartLabel.FUNCTIONAL): (0.93, 0.33, 0.15),
}
"""RGB per :class:`PartLabel`; unlabelled assets are drawn in OTHER's grey."""

_LIGHT = np.array([0.35, -0.55, 0.76]) / np.linalg.norm([0.35, -0.55, 0.76])


def display_vertices(asset: ObjectAsset) -> np.ndarray:
    """Vertices [V, 3] in the build frame (z up) when the asset records ``meta["build_to_canonical"]``, else as
    stored."""
    transform = asset.meta.get("build_to_canonical")
    if transform is None:
        return asset.vertices
    t = np.asarray(transform, dtype=np.float64)
    linear = t[:3, :3]
    return np.linalg.solve(linear, (asset.vertices - t[:3, 3]).T).T


def render_sheet(assets: list[ObjectAsset], out: str | Path, *, columns: int | None = None, thumb_px: int = 240,
                 elevation: float = 18.0, azimuth: float = -62.0) -> Path:
    """Draw ``assets`` into a grid PNG at ``out`` (thumbnail ``thumb_px`` pixels square); returns the path."""
    if not assets:
        raise AssetError("preview: no assets to draw")
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    count = len(assets)
    columns = columns or max(1, math.ceil(math.sqrt(count)))
    rows = math.ceil(count / columns)
    dpi = 100
    fig = plt.figure(figsize=(columns * thumb_px / dpi, rows * thumb_px / dpi), dpi=dpi)
    for k, asset in enumerate(assets):
        ax = fig.add_subplot(rows, columns, k + 1, projection="3d")
        vertices = display_vertices(asset)
        _, normals, _ = face_areas_normals(vertices, asset.faces)
        labels = asset.face_labels if asset.face_labels is not None else np.zeros(len(asset.faces), dtype=np.int8)
        base = np.array([LABEL_COLOURS.get(int(v), LABEL_COLOURS[0]) for v in range(3)])[np.clip(labels, 0, 2)]
        shade = 0.35 + 0.65 * np.clip(normals @ _LIGHT, 0.0, 1.0)
        colours = np.clip(base * shade[:, None], 0.0, 1.0)
        poly = Poly3DCollection(vertices[asset.faces], facecolors=colours, edgecolors="none", linewidths=0.0)
        ax.add_collection3d(poly)
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        centre, half = (low + high) / 2, float(np.max(high - low)) / 2
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=elevation, azim=azimuth)
        ax.set_axis_off()
        ax.set_title(f"{asset.name}\n{asset.extent * 100:.1f} cm", fontsize=7, pad=0)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.97, wspace=0, hspace=0.08)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
