"""CLI of the affordance stage: ``adfg-warp affordance annotate | transfer | eval``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from adfg_warp.errors import AssetError, ConfigError


def register(subparsers, common: argparse.ArgumentParser) -> None:
    """Add ``affordance`` and its sub-commands to the top-level parser."""
    parser = subparsers.add_parser("affordance", help="label templates, transfer labels to instances, measure accuracy")
    sub = parser.add_subparsers(dest="affordance_command", metavar="SUBCOMMAND", parser_class=type(parser))
    sub.required = True

    annotate = sub.add_parser("annotate", parents=[common], help="per-face labels of a template from part regions")
    annotate.add_argument("template", help="template mesh (any trimesh format, or a stored asset .ply)")
    annotate.add_argument("--from-regions", required=True, metavar="REGIONS.yaml",
                          help="YAML of labelled boxes/spheres/capsules in the template's frame (docs/affordance.md)")
    annotate.add_argument("--out", required=True,
                          help="labels .npz (face_labels), or a directory: the template is stored there as a "
                               "labelled asset")
    annotate.add_argument("--category", default=None, help="category of the template (when --out is a directory)")
    annotate.set_defaults(handler=run_annotate)

    transfer = sub.add_parser("transfer", parents=[common], help="label every asset of a directory from a template")
    transfer.add_argument("directory", help="asset directory (adfg-warp objects store: <name>.ply + <name>.npz)")
    transfer.add_argument("--template", required=True,
                          help="labelled template: a stored asset .ply, or a mesh with "
                               "--template-labels/--from-regions")
    transfer.add_argument("--template-labels", default=None, metavar="LABELS.npz", help="face labels of --template")
    transfer.add_argument("--from-regions", default=None, metavar="REGIONS.yaml", help="label --template from regions")
    transfer.add_argument("--category", default=None, help="category of unlabelled PLYs without an .npz")
    transfer.add_argument("--out", default=None, help="output directory (default: write labels in place)")
    transfer.set_defaults(handler=run_transfer)

    evaluate = sub.add_parser("eval", parents=[common], help="accuracy on procedural objects (paper's Table)")
    evaluate.add_argument("--category", default="drill", help="a category name or 'all'")
    evaluate.add_argument("--count", type=int, default=None, help="instances per category (default: config eval.count)")
    evaluate.set_defaults(handler=run_eval)


def _config(args) -> dict:
    from adfg_warp.config import load_stage_config

    return load_stage_config("affordance", args.config, args.overrides)


def _engine_parts(cfg: dict):
    from adfg_warp.affordance.features import GeometricConfig
    from adfg_warp.affordance.transfer import TransferConfig

    return GeometricConfig.from_dict(cfg["features"]), TransferConfig.from_dict(cfg["transfer"])


def _threads(cfg: dict) -> None:
    threads = int(cfg.get("eval", {}).get("torch_threads", 0))
    if threads > 0:
        import torch

        torch.set_num_threads(threads)


def run_annotate(args) -> dict:
    from adfg_warp.affordance.annotate import annotate_from_regions, load_mesh, save_face_labels
    from adfg_warp.objects.asset import ObjectAsset, PartLabel

    start = time.perf_counter()
    template = Path(args.template)
    labels = annotate_from_regions(template, args.from_regions)
    out = Path(args.out)
    if out.suffix.lower() == ".npz":
        save_face_labels(out, labels, template=template, regions=args.from_regions)
        written = out
    else:
        from adfg_warp.objects import store

        if template.suffix.lower() == ".ply" and template.with_suffix(".npz").is_file():
            asset = store.load_asset(template)
        else:
            from adfg_warp.objects.categories import CATEGORIES

            if args.category not in CATEGORIES:
                raise ConfigError(f"--category {args.category!r}: storing {template} as an asset needs one of "
                                  f"{', '.join(CATEGORIES)}")
            vertices, faces = load_mesh(template)
            asset = ObjectAsset(name=template.stem, category=args.category, vertices=vertices, faces=faces,
                                face_labels=None, source=str(template))
        asset = ObjectAsset(name=asset.name, category=asset.category, vertices=asset.vertices, faces=asset.faces,
                            face_labels=labels, source=asset.source, seed=asset.seed,
                            meta={**asset.meta, "labels_from_regions": str(args.from_regions)})
        written = store.save_assets([asset], out)
    counts = {label.name.lower(): int(np.count_nonzero(labels == label)) for label in PartLabel}
    return {"command": "affordance annotate", "template": str(template), "out": str(written),
            "face_count": int(labels.size), "faces": counts, "seconds": round(time.perf_counter() - start, 3)}


def _load_template(args, cfg: dict):
    """(points, normals, labels) sampled on the labelled template named on the command line."""
    from adfg_warp.affordance.annotate import annotate_from_regions, labels_from_asset, load_face_labels, load_mesh
    from adfg_warp.affordance.sampling import sample_surface
    from adfg_warp.objects import store

    path = Path(args.template)
    if args.from_regions is not None:
        vertices, faces = load_mesh(path)
        labels = annotate_from_regions(path, args.from_regions)
    elif args.template_labels is not None:
        vertices, faces = load_mesh(path)
        labels = load_face_labels(args.template_labels, faces.shape[0])
    else:
        asset = store.load_asset(path, category=args.category)
        vertices, faces, labels = asset.vertices, asset.faces, labels_from_asset(asset)
    samples = sample_surface(vertices, faces, int(cfg["sample"]["template_point_count"]), seed=args.seed,
                             name=str(path))
    return samples.points, samples.normals, labels[samples.face_index]


def run_transfer(args) -> dict:
    from adfg_warp.affordance.features import GeometricFeatures
    from adfg_warp.affordance.sampling import sample_surface
    from adfg_warp.affordance.transfer import AffordanceTransfer
    from adfg_warp.device import resolve_device, torch_device
    from adfg_warp.objects import store
    from adfg_warp.objects.asset import ObjectAsset, PartLabel

    cfg = _config(args)
    _threads(cfg)
    device = torch_device(resolve_device(args.device))
    start = time.perf_counter()
    features, transfer = _engine_parts(cfg)
    points, normals, labels = _load_template(args, cfg)
    engine = AffordanceTransfer(points, normals, labels, extractor=GeometricFeatures(features, device=device,
                                                                                     seed=args.seed),
                                config=transfer, device=device)
    assets = store.load_asset_dir(args.directory, category=args.category)
    out_dir = Path(args.out) if args.out else Path(args.directory)
    labelled, func_faces = [], []
    progress = _progress(len(assets), "transfer")
    for asset in assets:
        samples = sample_surface(asset.vertices, asset.faces, int(cfg["sample"]["point_count"]), seed=args.seed,
                                 name=asset.name)
        result = engine.transfer(samples.points, samples.normals, vertices=asset.vertices, faces=asset.faces)
        if not np.any(result.face_labels == PartLabel.FUNCTIONAL):
            raise AssetError(f"{asset.source}: no face was labelled functional; check the template's category")
        labelled.append(ObjectAsset(name=asset.name, category=asset.category, vertices=asset.vertices,
                                    faces=asset.faces, face_labels=result.face_labels, source=asset.source,
                                    seed=asset.seed, meta={**asset.meta, "labels_from_template": str(args.template)}))
        func_faces.append(int(np.count_nonzero(result.face_labels == PartLabel.FUNCTIONAL)))
        progress(1)
    progress(0, close=True)
    index = store.save_assets(labelled, out_dir)
    return {"command": "affordance transfer", "asset_count": len(labelled), "out": str(index),
            "functional_faces_mean": float(np.mean(func_faces)) if func_faces else 0.0,
            "device": device, "seconds": round(time.perf_counter() - start, 3)}


def _progress(total: int, desc: str):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        tqdm = None
    bar = tqdm(total=total, desc=desc, file=sys.stderr, leave=False) if tqdm else None

    def step(count: int, close: bool = False) -> None:
        if bar is None:
            return
        bar.update(count)
        if close:
            bar.close()

    return step


def run_eval(args) -> dict:
    from adfg_warp.affordance.evaluate import EvalSettings, evaluate_category, format_table
    from adfg_warp.device import resolve_device, torch_device
    from adfg_warp.objects.categories import CATEGORIES
    from adfg_warp.objects.generators import generate

    cfg = _config(args)
    _threads(cfg)
    device = torch_device(resolve_device(args.device))
    if args.category == "all":
        categories = list(CATEGORIES)
    elif args.category in CATEGORIES:
        categories = [args.category]
    else:
        raise ConfigError(f"--category {args.category!r}: expected 'all' or one of {', '.join(CATEGORIES)}")
    count = int(args.count if args.count is not None else cfg["eval"]["count"])
    settings = EvalSettings(count=count, point_count=int(cfg["sample"]["point_count"]),
                            template_point_count=int(cfg["sample"]["template_point_count"]),
                            batch_size=int(cfg["eval"]["batch_size"]), rotate=bool(cfg["eval"]["rotate"]))
    features, transfer = _engine_parts(cfg)
    progress = _progress(count * len(categories), "affordance eval")
    results = [evaluate_category(category, generate, seed=args.seed, settings=settings, features=features,
                                 transfer=transfer, device=device, progress=progress) for category in categories]
    progress(0, close=True)
    print(format_table(results))
    mean = lambda key: float(np.mean([r[key] for r in results]))  # noqa: E731
    return {"command": "affordance eval", "device": device, "seed": args.seed,
            "categories": {r["category"]: {k: v for k, v in r.items() if k != "category"} for r in results},
            "func_accuracy": mean("func_accuracy"), "grasp_accuracy": mean("grasp_accuracy"),
            "error_ratio": mean("error_ratio"), "seconds": round(sum(r["seconds"] for r in results), 3)}
