"""``adfg-warp assets generate | ingest | preview``: argument parsing glue for the objects stage."""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

from tqdm import tqdm

from adfg_warp.config import flag_arg
from adfg_warp.errors import AssetError
from adfg_warp.objects.categories import CATEGORIES
from adfg_warp.objects.generators import generate
from adfg_warp.objects.ingest import (
    MESH_SUFFIXES,
    UNIT_FACTORS,
    IngestFilters,
    IngestWarning,
    expand_paths,
    ingest_paths,
)
from adfg_warp.objects.store import load_asset_dir, save_assets


def _window(text: str) -> tuple[float, float] | None:
    if text.lower() in ("none", "off"):
        return None
    try:
        low, high = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LOW:HIGH or 'none', got {text!r}") from None
    return low, high


def cmd_generate(args: argparse.Namespace) -> dict:
    """Generate ``--count`` objects per category with seeds ``--seed .. --seed + count - 1`` into ``--out``."""
    categories = CATEGORIES if args.category == "all" else (args.category,)
    start = time.perf_counter()
    summary: dict = {"out": str(args.out), "categories": {}, "seed_first": args.seed}
    out = Path(args.out)
    batch: list = []
    with tqdm(total=args.count * len(categories), desc="assets generate", unit="obj",
              disable=args.no_progress or args.json) as bar:
        for category in categories:
            faces = []
            for seed in range(args.seed, args.seed + args.count):
                asset = generate(category, seed)
                batch.append(asset)
                faces.append(len(asset.faces))
                if len(batch) >= 64:
                    save_assets(batch, out)
                    batch = []
                bar.update(1)
            summary["categories"][category] = {"count": len(faces), "face_count_min": min(faces),
                                               "face_count_max": max(faces)}
    if batch:
        save_assets(batch, out)
    summary["count"] = args.count * len(categories)
    summary["seconds"] = round(time.perf_counter() - start, 3)
    return summary


def cmd_ingest(args: argparse.Namespace) -> dict:
    """Ingest mesh files / directories into ``--out``; the summary lists every rejected file with its reason."""
    overrides = {}
    if args.file_size_mb is not False:
        overrides["file_size_mb"] = args.file_size_mb
    if args.face_count is not False:
        overrides["face_count"] = None if args.face_count is None else tuple(int(v) for v in args.face_count)
    if args.require_watertight:
        overrides["require_watertight"] = True
    filters = IngestFilters.for_category(args.category, **overrides)
    start = time.perf_counter()
    if not expand_paths(args.paths):
        raise AssetError(f"{', '.join(args.paths)}: no mesh files ({', '.join(MESH_SUFFIXES)}) found")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IngestWarning)
        assets, rejected = ingest_paths(args.paths, args.category, unit=args.unit, keep=args.keep, filters=filters)
    for item in caught:
        if issubclass(item.category, IngestWarning):
            print(f"adfg-warp assets ingest: warning: {item.message}", file=sys.stderr)
        else:
            warnings.showwarning(item.message, item.category, item.filename, item.lineno)
    for item in rejected:
        print(f"adfg-warp assets ingest: rejected {item.path}: {item.reason}", file=sys.stderr)
    if not assets:
        raise AssetError(f"nothing ingested: all {len(rejected)} file(s) rejected (reasons above); nothing written "
                         f"to {args.out}")
    save_assets(assets, args.out)
    dropped = [a for a in assets if a.meta.get("dropped_component_count")]
    return {"out": str(args.out), "category": args.category, "accepted": len(assets), "rejected": len(rejected),
            "rejections": [{"path": r.path, "reason": r.reason} for r in rejected],
            "dropped_components": {a.name: {"count": a.meta["dropped_component_count"],
                                            "area_fraction": a.meta["dropped_area_fraction"]} for a in dropped},
            "not_watertight": sorted(a.name for a in assets if not a.meta["mesh"]["watertight"]),
            "units": sorted({a.meta.get("unit", "?") for a in assets}),
            "seconds": round(time.perf_counter() - start, 3)}


def cmd_preview(args: argparse.Namespace) -> dict:
    """Render a contact sheet of (at most ``--max-count``, evenly picked) assets of a directory."""
    from adfg_warp.objects.preview import render_sheet

    assets = load_asset_dir(args.dir)
    if len(assets) > args.max_count:
        step = len(assets) / args.max_count
        assets = [assets[int(k * step)] for k in range(args.max_count)]
    start = time.perf_counter()
    path = render_sheet(assets, args.out, columns=args.columns)
    return {"out": str(path), "drawn": len(assets), "seconds": round(time.perf_counter() - start, 3)}


def register(subparsers, common: argparse.ArgumentParser) -> None:
    """Add ``assets`` with its sub-commands ``generate``, ``ingest`` and ``preview``."""
    assets = subparsers.add_parser("assets", help="object assets: generate, ingest, preview")
    sub = assets.add_subparsers(dest="assets_command", metavar="ACTION", parser_class=type(assets))
    sub.required = True

    gen = sub.add_parser("generate", parents=[common], help="procedural objects with exact part labels")
    gen.add_argument("--category", required=True, choices=(*CATEGORIES, "all"))
    gen.add_argument("--count", type=flag_arg("assets generate", "count"), default=1,
                     help="objects per category (seeds --seed .. --seed+count-1)")
    gen.add_argument("--out", required=True, type=Path, metavar="DIR")
    gen.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    gen.set_defaults(handler=cmd_generate)

    ing = sub.add_parser("ingest", parents=[common],
                         help="mesh files (OBJ/PLY/STL/OFF/GLB/GLTF) into an asset directory")
    ing.add_argument("paths", nargs="+", metavar="PATH", help="mesh files or directories of them")
    ing.add_argument("--category", required=True, choices=CATEGORIES)
    ing.add_argument("--out", required=True, type=Path, metavar="DIR")
    ing.add_argument("--unit", default="auto", choices=("auto", "normalized", *UNIT_FACTORS))
    ing.add_argument("--keep", default="all", choices=("all", "largest"),
                     help="connected components to keep (default: all; largest warns with the dropped area)")
    ing.add_argument("--file-size-mb", type=_window, default=False, metavar="LOW:HIGH",
                     help="file size window in MB, or 'none' (default: the category config, off; the paper: 1:10)")
    ing.add_argument("--face-count", type=_window, default=False, metavar="LOW:HIGH",
                     help="face count window, or 'none' (default: the category config)")
    ing.add_argument("--require-watertight", action="store_true",
                     help="reject meshes with open or non-manifold edges, inconsistent winding or overlapping parts")
    ing.set_defaults(handler=cmd_ingest)

    pre = sub.add_parser("preview", parents=[common], help="contact sheet PNG of an asset directory")
    pre.add_argument("dir", type=Path, metavar="DIR")
    pre.add_argument("--out", required=True, type=Path, metavar="SHEET.png")
    pre.add_argument("--max-count", type=flag_arg("assets preview", "max-count"), default=64,
                     help="draw at most this many assets (evenly picked)")
    pre.add_argument("--columns", type=flag_arg("assets preview", "columns"), default=None)
    pre.set_defaults(handler=cmd_preview)
