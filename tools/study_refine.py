"""Does settled-grasp refinement pay (issue 15)? The six-axis test before and after ``adfg-warp refine``, per category.

    python tools/study_refine.py FILE.h5 --out REFINED.h5 [--rounds N] [--joints settled|unpressed|surface] [--seed S]
                                 [--collider sdf|mesh] [--set six_axis.KEY=VALUE ...] [--device cpu] [--json]

Runs ``adfg-warp validate FILE.h5`` (resumes: a validated file is not simulated again), ``adfg-warp refine FILE.h5
--out REFINED.h5`` and ``adfg-warp validate REFINED.h5`` with the same settings (the squeeze and collider given
explicitly), then prints one table row per category (and ``all``), over the source's accepted grasps ``n``:

- before: SR with the settle bound, without it (``SR_ub``) and SR_func, of the ``n`` source grasps;
- after: the refined grasps' accepted share (the same filters), and SR / SR_ub / SR_func of the refined accepted
  ones (``acc`` of them);
- usable grasps out of ``n`` (passed the filters and the test with the bound): source, refined, and ``either``
  (the source grasp where it passed, else its refined grasp);
- d_f and d_ip medians [mm] of the ``n`` source grasps and of their refined grasps;
- the test's settle motion p50 / p90 [mm] of the source grasps and of the refined accepted grasps.

Rows are joined by the refined file's provenance (``config['source_rows']``). ``--compare`` skips the three runs and
reads two files validated already.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

FIELDS = ["accepted", "validated", "valid_success", "valid_success_unbounded", "valid_func_success", "d_f", "d_ip",
          "valid_settle_displacement", "object_index"]


def _run(argv: list[str]) -> None:
    from adfg_warp.cli import main

    if main(argv) != 0:
        raise SystemExit(f"study_refine: `adfg-warp {' '.join(argv)}` failed")


def _read(path: str) -> tuple[dict, dict, np.ndarray]:
    from adfg_warp.dataset.store import GraspStore

    store = GraspStore.open(path)
    objects = store.read_objects()
    return store.attrs(), store.read_grasps(FIELDS), np.asarray(objects["category"])


def _pct(mask: np.ndarray, of: np.ndarray) -> str:
    n = int(np.count_nonzero(of))
    return f"{100.0 * np.count_nonzero(mask & of) / n:.0f} %" if n else "-"


def _p(values: np.ndarray, q: float) -> float:
    return round(float(np.percentile(values, q)), 1) if len(values) else float("nan")


def compare(source: str, refined: str) -> list[dict]:
    """One dict per category (and ``all``) of the numbers listed in the module docstring."""
    _, g, categories = _read(source)
    attrs, r, _ = _read(refined)
    rows = np.asarray(attrs["config"]["source_rows"], np.int64)
    if len(rows) != len(r["accepted"]):
        raise SystemExit(f"study_refine: {refined} has {len(r['accepted'])} rows, its source_rows {len(rows)}")
    if not g["validated"][rows].all():
        raise SystemExit(f"study_refine: {source}: validate its accepted grasps first")
    cat = categories[g["object_index"][rows]]
    ok_src = g["valid_success"][rows].astype(bool)
    acc = r["accepted"].astype(bool)
    valid = acc & r["validated"].astype(bool)
    if not np.array_equal(valid, acc):
        raise SystemExit(f"study_refine: {refined}: validate its accepted grasps first")
    ok_ref = valid & r["valid_success"].astype(bool)
    out = []
    for name in [*sorted(set(cat)), "all"]:
        sel = np.ones(len(rows), bool) if name == "all" else cat == name
        n = int(sel.sum())
        out.append({
            "category": name, "n": n,
            "SR_before": _pct(ok_src, sel), "SR_ub_before": _pct(g["valid_success_unbounded"][rows].astype(bool), sel),
            "SRfunc_before": _pct(g["valid_func_success"][rows].astype(bool), sel),
            "accepted_after": _pct(acc, sel), "acc": int((acc & sel).sum()), "SR_after": _pct(ok_ref, valid & sel),
            "SR_ub_after": _pct(r["valid_success_unbounded"].astype(bool), valid & sel),
            "SRfunc_after": _pct(r["valid_func_success"].astype(bool), valid & sel),
            "usable_source": int((ok_src & sel).sum()), "usable_refined": int((ok_ref & sel).sum()),
            "usable_either": int(((ok_src | ok_ref) & sel).sum()),
            "usable_func_source": int((g["valid_func_success"][rows].astype(bool) & sel).sum()),
            "usable_func_either": int(((g["valid_func_success"][rows].astype(bool) | (valid & r["valid_func_success"]
                                                                                      .astype(bool))) & sel).sum()),
            "d_f_mm": [_p(1e3 * g["d_f"][rows][sel], 50), _p(1e3 * r["d_f"][sel], 50)],
            "d_ip_mm": [_p(1e3 * g["d_ip"][rows][sel], 50), _p(1e3 * r["d_ip"][sel], 50)],
            "settle_mm_before": [_p(1e3 * g["valid_settle_displacement"][rows][sel], q) for q in (50, 90)],
            "settle_mm_after": [_p(1e3 * r["valid_settle_displacement"][valid & sel], q) for q in (50, 90)]})
    return out


def table(rows: list[dict]) -> str:
    head = ("| category | n | SR / SR_ub / SR_func before | accepted after | SR / SR_ub / SR_func after (acc) | "
            "usable: source / refined / either | func usable: source / either | d_f mm before → after | "
            "d_ip mm before → after | settle mm p50/p90 before → after |")
    lines = [head, "|" + "---|" * 10]
    for x in rows:
        lines.append(f"| {x['category']} | {x['n']} | {x['SR_before']} / {x['SR_ub_before']} / {x['SRfunc_before']} | "
                     f"{x['accepted_after']} | {x['SR_after']} / {x['SR_ub_after']} / {x['SRfunc_after']} "
                     f"({x['acc']}) | {x['usable_source']} / {x['usable_refined']} / {x['usable_either']} | "
                     f"{x['usable_func_source']} / {x['usable_func_either']} | "
                     f"{x['d_f_mm'][0]} → {x['d_f_mm'][1]} | {x['d_ip_mm'][0]} → {x['d_ip_mm'][1]} | "
                     f"{'/'.join(map(str, x['settle_mm_before']))} → {'/'.join(map(str, x['settle_mm_after']))} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--out", required=True)
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--joints", default="settled")
    parser.add_argument("--seed", type=int, default=0, help="the source's synth --seed")
    parser.add_argument("--collider", default="sdf")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--compare", action="store_true", help="only compare two files validated already")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    common = ["--device", args.device, "--collider", args.collider, *[x for s in args.set for x in ("--set", s)]]
    if not args.compare:
        _run(["validate", args.file, *common])
        _run(["refine", args.file, "--out", args.out, "--rounds", str(args.rounds), "--joints", args.joints,
              "--seed", str(args.seed), *common])
        _run(["validate", args.out, *common])
    rows = compare(args.file, args.out)
    print(json.dumps(rows) if args.json else table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
