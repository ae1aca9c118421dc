"""Screenshot of a grasp viewer page in headless Chromium, and whether its 3-D view is blank.

    python tools/screenshot_html.py OUT/grasps.html shot.png

Runs Debian's ``chromium`` (``apt-get install -y chromium``) without a display or GPU (SwiftShader's software
WebGL), waits ``--budget-ms`` of virtual time for the page to draw, and prints one JSON line: the screenshot path and,
over the WebGL canvas (the page's left part, the side list of ``SIDE_PX`` pixels cut off), the pixel variance of the
grey levels, the share of non-white pixels and the share of the grasp part's blue. Exit 0 when the canvas is drawn
(variance above ``--min-variance``), 1 when it is blank, 2 when Chromium is missing or fails.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

SIDE_PX = 310
"""Width of the page's side list (300 px) and its border, right of the canvas."""
LEGEND_PX = 50
"""Height of the legend strip at the canvas's foot (text, drawn whatever WebGL does)."""


def chromium() -> str | None:
    """The Chromium executable on PATH (``chromium`` or ``chromium-browser``), or ``None``."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(page: str | Path, png: str | Path, *, width: int = 1000, height: int = 650, budget_ms: int = 5000,
               timeout_s: float = 120.0) -> Path:
    """Take the screenshot of ``page`` into ``png`` (headless, software WebGL); raises ``RuntimeError`` when Chromium
    is missing or writes nothing."""
    exe = chromium()
    if exe is None:
        raise RuntimeError("chromium is not installed: apt-get install -y chromium")
    png = Path(png).resolve()
    png.unlink(missing_ok=True)
    run = subprocess.run([exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                          "--enable-unsafe-swiftshader", f"--window-size={width},{height}",
                          f"--virtual-time-budget={budget_ms}", f"--screenshot={png}", Path(page).resolve().as_uri()],
                         capture_output=True, text=True, timeout=timeout_s)
    if not png.is_file():
        raise RuntimeError(f"chromium wrote no screenshot (exit {run.returncode}): {run.stderr.strip()[-400:]}")
    return png


def canvas_stats(png: str | Path) -> dict:
    """Pixel statistics of the canvas part of a viewer screenshot (RGB in 0..1)."""
    import matplotlib.image as mpimg

    image = np.asarray(mpimg.imread(png), np.float64)[..., :3]
    canvas = image[: max(1, image.shape[0] - LEGEND_PX), : max(1, image.shape[1] - SIDE_PX)]
    grey = canvas.mean(-1)
    r, g, b = canvas[..., 0], canvas[..., 1], canvas[..., 2]
    return {"size": [int(image.shape[1]), int(image.shape[0])], "canvas_variance": float(grey.var()),
            "non_white": float(np.any(canvas < 0.97, axis=-1).mean()),
            "grasp_blue": float(((b > r + 0.15) & (b > 0.5)).mean()),
            "hand_skin": float(((r > 0.7) & (g > 0.5) & (g < r - 0.04) & (b < g - 0.04)).mean())}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("page", help="HTML page (dataset export --format html, synth --preview)")
    parser.add_argument("png", help="screenshot to write")
    parser.add_argument("--width", type=int, default=1000)
    parser.add_argument("--height", type=int, default=650)
    parser.add_argument("--budget-ms", type=int, default=5000, help="virtual time the page gets to draw [ms]")
    parser.add_argument("--min-variance", type=float, default=1e-3,
                        help="canvas grey-level variance below which the view counts as blank")
    args = parser.parse_args(argv)
    if not Path(args.page).is_file():
        print(f"screenshot_html: {args.page}: no such page", file=sys.stderr)
        return 2
    try:
        png = screenshot(args.page, args.png, width=args.width, height=args.height, budget_ms=args.budget_ms)
    except (RuntimeError, subprocess.TimeoutExpired) as exc:
        print(f"screenshot_html: {exc}", file=sys.stderr)
        return 2
    stats = canvas_stats(png)
    stats.update(png=str(png), blank=stats["canvas_variance"] < args.min_variance)
    print(json.dumps(stats))
    return 1 if stats["blank"] else 0


if __name__ == "__main__":
    sys.exit(main())
