"""Regenerate the USD articulations of the built-in hands in usd_assets/ (``python tools/convert_usd.py``).

Each ``usd_assets/<hand>.usda`` is written by ``adfg_warp.usd.convert.hand_to_usd`` from the packaged hand spec
``configs/hands/<hand>.yaml``; ``tests/usd/test_convert.py`` regenerates them and fails when they differ.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def convert(hands: list[str], out_dir: Path) -> list[Path]:
    """Write ``<out_dir>/<hand>.usda`` for each hand name; return the paths."""
    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.usd.convert import hand_to_usd

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in hands:
        path = out_dir / f"{name}.usda"
        hand_to_usd(load_hand_spec(name), path)
        paths.append(path)
    return paths


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    from adfg_warp.hands.spec import list_builtin_hands

    parser.add_argument("--hands", nargs="+", default=list_builtin_hands(),
                        help="built-in hand names or spec paths (default: every built-in hand)")
    parser.add_argument("--out", default=str(REPO / "usd_assets"), help="output directory (default: usd_assets/)")
    args = parser.parse_args(argv)
    for path in convert(args.hands, Path(args.out)):
        print(path)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
