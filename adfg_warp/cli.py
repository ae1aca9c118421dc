"""The ``adfg-warp`` command line: argument parsing only; every sub-command calls one function of a stage.

Each stage contributes its sub-commands through a ``commands`` module with ``register(subparsers, common)``, where
``common`` is the parent parser carrying the options every command has (``--device``, ``--config``, ``--seed``,
``--json``). The registered handler receives the parsed namespace and returns a JSON-able summary dict, which is
printed as one line when ``--json`` is given.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys

from adfg_warp.errors import AdfgError

_COMMAND_MODULES = (
    "adfg_warp.hands.commands",
    "adfg_warp.objects.commands",
    "adfg_warp.affordance.commands",
    "adfg_warp.synthesis.commands",
    "adfg_warp.validation.commands",
    "adfg_warp.validation.refine_job",
    "adfg_warp.dataset.commands",
    "adfg_warp.learning.commands",
    "adfg_warp.executor.commands",
)


def _common_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    group = common.add_argument_group("common options")
    group.add_argument("--device", default=None, help="cpu or cuda:N (default: cuda:0 when present, else cpu)")
    group.add_argument("--config", default=None, metavar="FILE.yaml", help="YAML file layered over the defaults")
    group.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override one config value, e.g. --set optimize.steps=100 (repeatable)")
    group.add_argument("--seed", type=int, default=0, help="random seed (same seed, same output)")
    group.add_argument("--json", action="store_true", help="print a final one-line JSON summary")
    return common


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="adfg-warp", description="Functional dexterous grasp datasets on Warp and Newton.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    common = _common_parser()
    for name in _COMMAND_MODULES:
        if importlib.util.find_spec(name) is None:
            continue  # stage not built yet
        importlib.import_module(name).register(sub, common)
    return parser


def main(argv: list[str] | None = None) -> int:
    import warp as wp

    from adfg_warp.device import init_warp

    wp.config.log_level = wp.LOG_WARNING  # no init banner or per-module load lines between our progress bars and JSON
    parser = build_parser()
    args = parser.parse_args(argv)
    init_warp()  # before any stage touches Warp: no CUDA-driver line on machines without one
    try:
        summary = args.handler(args)
    except AdfgError as exc:
        print(f"adfg-warp {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"adfg-warp {args.command}: interrupted", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(summary if summary is not None else {}, sort_keys=True, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
