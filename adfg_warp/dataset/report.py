"""``adfg-warp dataset report``: from one synthesized and validated file, per hand × category and per scale bucket
(or per scale): synthesized, accepted, failures per filter, validated, SR with and without the settle bound, SR_func,
the failed-phase histogram and the settle motion's quantiles.

Per-group synthesis counts need every synthesized grasp in the file (``synth --keep-rejected``): the per-unit counts
the writer stores span several (object, scale) entries. Without them a group's ``synthesized`` and filter figures are
``None`` and only the file's totals (from ``/progress/synthesized``) are given. Validation figures are over the
validated grasps of a group; a file validated before issue 15 has no settle fields (their figures are ``None``).
"""

from __future__ import annotations

import numpy as np

from adfg_warp.dataset.schema import REJECT_REASONS
from adfg_warp.dataset.store import GraspStore

PHASES = ("+x", "-x", "+y", "-y", "+z", "-z")
"""Force phases in ``valid_failed_phase`` order (adfg_warp/validation/config.py: AXIS_NAMES)."""
BUCKETS = 3
"""Scale buckets: thirds of the scale grid (0–4, 5–9, 10–14 of 15 scales); a row's label names the scale indices it
holds."""
QUANTILES = (50, 90, 100)
_SETTLE = ("valid_success_unbounded", "valid_failed_phase", "valid_settle_displacement", "valid_settle_rotation")


def _rate(num: int, den: int) -> float | None:
    return num / den if den else None


def _quantiles(values: np.ndarray, scale: float) -> dict[str, float] | None:
    values = values[np.isfinite(values)]
    if not len(values):
        return None
    return {f"p{q}": round(float(np.percentile(values, q)) * scale, 3) for q in QUANTILES}


def group_figures(g: dict, rows: np.ndarray, *, all_kept: bool) -> dict:
    """Figures of the grasp ``rows`` of the arrays ``g`` (``/grasps`` fields)."""
    accepted = int(g["accepted"][rows].sum())
    out: dict = {"stored": int(len(rows)), "accepted": accepted}
    if all_kept:
        mask = g["reject_mask"][rows].astype(np.int64)
        out.update(synthesized=int(len(rows)), accepted_rate=_rate(accepted, len(rows)),
                   failed={name: int(np.count_nonzero(mask & (1 << bit))) for bit, name in enumerate(REJECT_REASONS)})
    else:
        out.update(synthesized=None, accepted_rate=None, failed=None)
    v = rows[g["validated"][rows].astype(bool)]
    n = len(v)
    out.update(validated=n, sr=_rate(int(g["valid_success"][v].sum()), n),
               sr_func=_rate(int(g["valid_func_success"][v].sum()), n))
    if "valid_settle_displacement" not in g:
        out.update(sr_unbounded=None, failed_phase=None, settle_displacement_mm=None, settle_rotation_deg=None)
        return out
    held = g["valid_success_unbounded"][v].astype(bool)
    phase = g["valid_failed_phase"][v].astype(np.int64)
    hist = {name: int(np.count_nonzero(~held & (phase == k))) for k, name in enumerate(PHASES)}
    hist["settle"] = int(np.count_nonzero(held & ~g["valid_success"][v].astype(bool)))
    out.update(sr_unbounded=_rate(int(held.sum()), n), failed_phase=hist,
               settle_displacement_mm=_quantiles(g["valid_settle_displacement"][v], 1e3),
               settle_rotation_deg=_quantiles(g["valid_settle_rotation"][v], 180.0 / np.pi))
    return out


def dataset_report(path: str, *, per_scale: bool = False) -> dict:
    """The report of one dataset (see the module docstring); ``per_scale``: one group per scale index instead of
    per bucket (:data:`BUCKETS`)."""
    store = GraspStore.open(path)
    attrs = store.attrs()
    objects = store.read_objects()
    names = ["object_index", "scale_index", "accepted", "reject_mask", "validated", "valid_success",
             "valid_func_success"]
    have = set(store.read_grasps(rows=slice(0, 0)))
    names += [k for k in _SETTLE if k in have]
    g = store.read_grasps(names)
    counts = store.read_progress()["synthesized"]
    total = len(g["accepted"])
    known = len(counts) > 0 and bool(np.all(counts[:, 0] >= 0))
    synthesized = int(counts[:, 0].sum()) if known else None
    all_kept = synthesized == total if known else False
    hand = str(attrs.get("hand", "?"))
    category = objects["category"][g["object_index"]].astype(str) if total else np.array([], dtype=str)
    scale = g["scale_index"].astype(np.int64)
    scale_count = max(int(attrs.get("scale_count", 15)), 1)
    groups = []
    for cat in sorted(set(category.tolist())):
        in_cat = category == cat
        bucket = scale if per_scale else scale * BUCKETS // scale_count
        keys = sorted(set(bucket[in_cat].tolist()))
        groups.append({"hand": hand, "category": cat, "scales": "all",
                       **group_figures(g, np.nonzero(in_cat)[0], all_kept=all_kept)})
        for k in keys:
            sel = in_cat & (bucket == k)
            members = np.unique(scale[sel])
            label = str(members.min()) if members.min() == members.max() else f"{members.min()}-{members.max()}"
            groups.append({"hand": hand, "category": cat, "scales": label,
                           **group_figures(g, np.nonzero(sel)[0], all_kept=all_kept)})
    overall = group_figures(g, np.arange(total), all_kept=all_kept)
    if known:
        overall.update(synthesized=synthesized, accepted_rate=_rate(int(counts[:, 1].sum()), synthesized),
                       failed={name: int(counts[:, 2 + bit].sum()) for bit, name in enumerate(REJECT_REASONS)})
    return {"file": str(path), "hand": hand, "all_synthesized_stored": all_kept, "per_scale": per_scale,
            "overall": {"hand": hand, "category": "all", "scales": "all", **overall}, "groups": groups}


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f}%"


def _q(d: dict | None) -> str:
    return "-" if d is None else "/".join(f"{d[f'p{q}']:.1f}" for q in QUANTILES)


def report_lines(report: dict) -> list[str]:
    """The report as text: one table row per group, the overall row last (failures per filter and per phase are
    counts; settle motion: p50/p90/max)."""
    short = {"d_g": "dG", "d_f": "dF", "d_ip": "dIP", "d_sp": "dSP", "non_finite": "nan"}
    cols = [*PHASES, "settle"]
    head = (f"{'category':14s} {'scales':>6s} {'synth':>6s} {'acc':>5s} {'acc%':>5s} |"
            + "".join(f" {short[r]:>4s}" for r in REJECT_REASONS)
            + f" | {'valid':>5s} {'SR':>5s} {'SR_ub':>5s} {'SRfn':>5s} |" + "".join(f" {c:>3s}" for c in cols)
            + f" | {'settle mm':>16s} {'settle deg':>16s}")
    note = "" if report["all_synthesized_stored"] else (
        " (rejected grasps not stored: synthesized and filter counts only in the 'all' row)")
    lines = [f"{report['file']}: hand {report['hand']}{note}", head]
    for row in [*report["groups"], report["overall"]]:
        failed = "".join(f" {'-' if row['failed'] is None else row['failed'][r]:>4}" for r in REJECT_REASONS)
        phases = "".join(f" {'-' if row['failed_phase'] is None else row['failed_phase'][c]:>3}" for c in cols)
        synth = "-" if row["synthesized"] is None else str(row["synthesized"])
        lines.append(f"{row['category']:14s} {row['scales']:>6s} {synth:>6s} {row['accepted']:5d} "
                     f"{_pct(row['accepted_rate']):>5s} |{failed} | {row['validated']:5d} {_pct(row['sr']):>5s} "
                     f"{_pct(row['sr_unbounded']):>5s} {_pct(row['sr_func']):>5s} |{phases} | "
                     f"{_q(row['settle_displacement_mm']):>16s} {_q(row['settle_rotation_deg']):>16s}")
    return lines
