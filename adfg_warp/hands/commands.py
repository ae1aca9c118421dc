"""CLI sub-commands of the hands stage: ``hands list | show | export | import | preview``."""

from __future__ import annotations

import argparse
import math
import sys

from adfg_warp.device import resolve_device
from adfg_warp.errors import HandSpecError


def _list(args: argparse.Namespace) -> dict:
    from adfg_warp.hands.spec import list_builtin_hands, load_hand_spec

    names = list_builtin_hands()
    for name in names:
        spec = load_hand_spec(name)
        print(f"{name:10s} dof={spec.dof_count:2d} links={len(spec.links):2d}  {spec.description}")
    return {"command": "hands list", "hands": names}


def _limits(lo: float, hi: float, kind: str) -> str:
    if kind == "prismatic":
        return f"[{lo:+.4f}, {hi:+.4f}] m"
    return f"[{math.degrees(lo):+7.1f}, {math.degrees(hi):+7.1f}] deg"


def _show(args: argparse.Namespace) -> dict:
    from adfg_warp.hands.model import HandModel
    from adfg_warp.hands.spec import load_hand_spec

    spec = load_hand_spec(args.hand)
    model = HandModel.from_spec(spec, resolve_device(args.device), seed=args.seed)
    flex = dict(spec.flexion)
    print(f"hand {spec.name}: root {spec.root}, {len(spec.links)} links, {model.joint_count} movable joints, "
          f"dof {spec.dof_count}  ({spec.source})")
    print(f"{'joint':14s} {'type':9s} {'parent':14s} {'child':14s} {'limits':24s} {'flex':4s} mimic")
    for j in spec.joints:
        limits = _limits(j.lower, j.upper, j.type) if j.movable else "-"
        mimic = f"{j.mimic.scale:g}*{j.mimic.joint}{j.mimic.offset:+g}" if j.mimic else "-"
        sign = {1.0: "+", -1.0: "-"}.get(flex.get(j.name), "")
        print(f"{j.name:14s} {j.type:9s} {j.parent:14s} {j.child:14s} {limits:24s} {sign:4s} {mimic}")
    sizes = {name: model.point_count(name) for name in ("surface", "contact", "anchor_grasp", "anchor_func")}
    sizes["primitives"] = int(model.host["prim_link"].shape[0])
    sizes["prim_pairs"] = int(model.host["prim_pair"].shape[0])
    print("point sets: " + ", ".join(f"{k} {v}" for k, v in sizes.items()))
    for f in spec.functional:
        print(f"functional {f.name}: {len(f.anchors)} anchors, GF options {', '.join(g.name for g in f.gf)}")
    return {"command": "hands show", "hand": spec.name, "dof": spec.dof_count, "links": len(spec.links),
            "joints": model.joint_count, "functional": [f.name for f in spec.functional], **sizes}


def _export(args: argparse.Namespace) -> dict:
    from adfg_warp.hands.export import export_hand
    from adfg_warp.hands.spec import load_hand_spec

    spec = load_hand_spec(args.hand)
    options = {"free_root": True} if args.free_root and args.format == "mjcf" else {}
    path = export_hand(spec, args.out, args.format, **options)
    print(f"wrote {path} ({args.format}, {len(spec.links)} links)")
    return {"command": "hands export", "hand": spec.name, "format": args.format, "out": str(path)}


def _import(args: argparse.Namespace) -> dict:
    from adfg_warp.hands.importer import import_hand
    from adfg_warp.hands.spec import save_hand_spec

    if args.anchors is None and not args.auto_anchors:
        raise HandSpecError("hands import: give --anchors ANCHORS.yaml, --auto-anchors, or both (the YAML's sets "
                            "then win over the derived ones)")
    warnings: list[str] = []
    anchors = args.anchors
    if args.name:
        from adfg_warp.hands.importer import read_anchor_yaml

        anchors = {**read_anchor_yaml(anchors)[0], "name": args.name}
    spec = import_hand(args.file, anchors, seed=args.seed, auto_anchors=args.auto_anchors, warnings=warnings)
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)
    path = save_hand_spec(spec, args.out)
    print(f"wrote {path}: {spec.name}, {len(spec.links)} links, dof {spec.dof_count}"
          + (f", {len(warnings)} warning(s)" if warnings else ""))
    return {"command": "hands import", "hand": spec.name, "dof": spec.dof_count, "links": len(spec.links),
            "out": str(path), "warnings": warnings}


def _preview(args: argparse.Namespace) -> dict:
    from adfg_warp.hands.preview import render_hand_preview
    from adfg_warp.hands.spec import load_hand_spec

    spec = load_hand_spec(args.hand)
    paths = render_hand_preview(spec, args.out, seed=args.seed)
    for p in paths:
        print(f"wrote {p}")
    return {"command": "hands preview", "hand": spec.name, "out": [str(p) for p in paths]}


def register(subparsers, common: argparse.ArgumentParser) -> None:
    """Add ``hands`` and its sub-commands to the top-level parser."""
    hands = subparsers.add_parser("hands", help="hand specs: list, show, export, import, preview")
    sub = hands.add_subparsers(dest="hands_command", metavar="SUBCOMMAND", parser_class=type(hands))
    sub.required = True

    p = sub.add_parser("list", parents=[common], help="list the built-in hands")
    p.set_defaults(handler=_list)

    p = sub.add_parser("show", parents=[common], help="joint table and part-set sizes of a hand")
    p.add_argument("hand", metavar="NAME|PATH.yaml")
    p.set_defaults(handler=_show)

    p = sub.add_parser("export", parents=[common], help="write a hand as URDF or MJCF")
    p.add_argument("hand", metavar="NAME|PATH.yaml")
    p.add_argument("--format", choices=("urdf", "mjcf"), required=True)
    p.add_argument("--out", required=True, metavar="FILE")
    p.add_argument("--free-root", action="store_true", help="MJCF: add a free joint on the root body")
    p.set_defaults(handler=_export)

    p = sub.add_parser("import", parents=[common],
                       help="build a hand spec YAML from a URDF/MJCF file and an anchor YAML")
    p.add_argument("file", metavar="HAND.urdf|HAND.xml")
    p.add_argument("--anchors", metavar="ANCHORS.yaml", help="named sets and importer options (file frames)")
    p.add_argument("--auto-anchors", action="store_true",
                   help="derive pads, palm patch, GF/FA axes, contacts, flexion, closed posture and ignore pairs "
                        "from the geometry (a spec .yaml is accepted too: its sets are derived anew)")
    p.add_argument("--name", help="the hand's name (default: the anchor YAML's name, else the file name)")
    p.add_argument("--out", required=True, metavar="SPEC.yaml")
    p.set_defaults(handler=_import)

    p = sub.add_parser("preview", parents=[common],
                       help="picture of a hand at rest and closed with its pads, anchors and flexion arrows")
    p.add_argument("hand", metavar="NAME|PATH.yaml")
    p.add_argument("--out", required=True, metavar="HAND.png", help="PNG; a USD stage HAND.usda is written beside")
    p.set_defaults(handler=_preview)
