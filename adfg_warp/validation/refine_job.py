"""The ``refine`` job: a dataset's accepted grasps → their settled grasps, measured and filtered, as a new dataset.

Per work unit (one simulation batch of the source's accepted grasps, in the six-axis test's batch order): run the
test's settle phase (``validation/refine.py``: :func:`settle`), re-express the settled state as grasp
parameters (:func:`refined_q`), ``rounds`` times; then measure and filter the result with the synthesis code
(:func:`grasp_records`) and commit it through :class:`~adfg_warp.dataset.store.GraspStore` (journalled:
a killed run leaves nothing half-written and the same command resumes it). Every source grasp gives one row,
accepted or not; ``validate`` tests the accepted ones with the unchanged test. Provenance lives in the ``config``
attribute (as ``adfg-warp predict`` does): the source file's sha256 and plan hash, the rounds, the joint choice, the
six-axis settings of the settle, the synthesis config the filters used, and ``source_rows`` (the source row of every
output row, in order) and ``origin_rows`` (the row in the first, synthesized file when the source was refined too).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from adfg_warp.dataset.integrity import file_sha256
from adfg_warp.errors import ConfigError, DatasetError
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.validation.refine import JOINT_MODES, press_of, refined_q, settle, surface_q

SOURCE = "adfg-warp refine"
"""The ``config['source']`` of a refined dataset."""


@dataclass
class RefineRequest:
    """Everything ``adfg-warp refine`` needs, after CLI parsing."""

    source: Path
    out: Path
    six_axis: dict
    """The validation config's ``six_axis`` section (the settle phase's settings)."""
    device: str
    rounds: int = 1
    joints: str = "settled"
    seed: int = 0
    """The source's ``synth --seed`` (the hand model's surface samples: ``d_ip_surface``)."""
    limit: int | None = None
    all_grasps: bool = False
    """Refine rejected grasps too (default: the accepted ones)."""
    overwrite: bool = False
    progress: bool = True


def synth_config_of(config: dict) -> dict:
    """The synthesis config a dataset's grasps were filtered with: its own, or a derived dataset's ``synth``."""
    return config["synth"] if "source" in config and "synth" in config else config


class _Source:
    """The source dataset as the job reads it: attributes, grasp fields, objects, and what the test and the metrics
    need of the chosen rows."""

    def __init__(self, req: RefineRequest):
        from adfg_warp.config import load_stage_config, merge
        from adfg_warp.dataset.store import GraspStore
        from adfg_warp.hands.spec import spec_from_attrs
        from adfg_warp.synthesis.batch import LOSS_TERMS
        from adfg_warp.validation.commands import load_validation_inputs, selected_rows

        path = str(req.source)
        store = GraspStore.open(path)
        self.attrs = attrs = store.attrs()
        if "hand_spec" not in attrs:
            raise DatasetError(f"{path}: attribute hand_spec missing; the file was not written by `adfg-warp synth`")
        if list(attrs["loss_terms"]) != list(LOSS_TERMS):
            raise DatasetError(f"{path}: loss_terms {attrs['loss_terms']} are not this version's {list(LOSS_TERMS)}; "
                               "synthesize it again with this adfg-warp")
        self.spec = spec_from_attrs(attrs, path)
        self.config = synth_config_of(attrs["config"])
        self.merged = merge(load_stage_config("synth"), self.config, source=f"{path}: config")
        self.g = store.read_grasps()
        rows = selected_rows(self.g, limit=req.limit, all_grasps=req.all_grasps)
        if not len(rows):
            raise DatasetError(f"{path}: no {'' if req.all_grasps else 'accepted '}grasps to refine"
                               + ("" if req.all_grasps else " (--all refines rejected ones too)"))
        self.inputs = load_validation_inputs(path, rows=rows, write=False)
        self.objects = store.read_objects()
        self.store = store
        self.hand_model = None
        """The job's ``HandModel`` and ``BaseCache`` for the metrics, made by the first unit (:func:`refine_unit`)."""
        self.bases = None


def _object_rows(src: _Source, object_index: np.ndarray) -> tuple[list[dict], dict[int, object]]:
    """``/objects`` rows (``commit_unit``'s form) and the unscaled assets of the given stored objects."""
    o_all = src.objects
    rows, assets = [], {}
    for o in sorted(set(int(i) for i in object_index)):
        vertices, faces, labels = src.store.object_mesh(o)
        rows.append({"name": o_all["name"][o], "category": o_all["category"][o], "source": o_all["source"][o],
                     "seed": int(o_all["seed"][o]), "file_hash": o_all["file_hash"][o],
                     "extent": float(o_all["extent"][o]), "scale_sizes": o_all["scale_sizes"][o],
                     "vertices": vertices, "faces": faces, "face_labels": labels,
                     "raw_to_canonical": o_all["raw_to_canonical"][o]})
        assets[o] = ObjectAsset(name=str(o_all["name"][o]), category=str(o_all["category"][o]),
                                vertices=np.asarray(vertices, np.float64), faces=np.asarray(faces, np.int64),
                                face_labels=np.asarray(labels, np.int8))
    return rows, assets


def refine_unit(src: _Source, chunk: np.ndarray, unit_id: int, req: RefineRequest, cfg) -> tuple[dict, list, dict]:
    """One unit: ``chunk`` (indices into the chosen rows) settled and re-expressed ``req.rounds`` times, measured and
    filtered → ``(records, /objects rows, settle motion per round)``."""
    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.six_axis import _squeeze_objects

    inputs, g = src.inputs, src.g
    rows = inputs.rows[chunk]
    hand = hand_arrays_from_spec(src.spec)
    opened = req.joints != "settled"
    flexion = hand.flexion_dof if opened else None
    press = press_of(cfg) if opened else 0.0
    q, obj = inputs.q[chunk], inputs.grasp_object[chunk]
    surface = _squeeze_objects(inputs.assets, obj, dataclasses.replace(cfg, squeeze="contact")) \
        if req.joints == "surface" else None
    motion = {}
    for r in range(req.rounds):
        s = settle(src.spec, inputs.assets, q, obj, cfg, req.device)
        motion[r + 1] = (s.displacement, s.rotation)
        q = refined_q(s.object_p, s.object_quat, s.joints, hand.joint_lower, hand.joint_upper, flexion=flexion,
                      press=press)
        if surface is not None:
            q = surface_q(src.spec, q, surface, obj, cfg, press, req.device)
    object_rows, bases = _object_rows(src, g["object_index"][rows])
    pairs = [(int(g["object_index"][r]), float(g["object_scale"][r])) for r in rows]
    keys = sorted(set(pairs))
    where = {k: e for e, k in enumerate(keys)}
    entry = np.array([where[k] for k in pairs], np.int32)
    if src.hand_model is None:  # once per job: the hand's samples and each object's base (SDF grid) are reused
        from adfg_warp.hands.model import HandModel
        from adfg_warp.synthesis.pipeline import BaseCache

        src.hand_model = HandModel.from_spec(src.spec, req.device, seed=req.seed)
        src.bases = BaseCache(src.merged, req.device)
    rec = grasp_records(src.spec, [bases[o] for o, _ in keys], [s for _, s in keys], q, entry,
                        g["functional_finger"][rows], g["init_option"][rows], src.merged, req.device, seed=req.seed,
                        hand=src.hand_model, bases=src.bases)
    rec["steps"] = g["steps"][rows]  # the optimization the grasp had; refining takes no step
    rec["object_name"] = [str(src.objects["name"][o]) for o in g["object_index"][rows]]
    for key in ("scale_index", "object_scale", "scale_factor"):
        rec[key] = g[key][rows]
    rec["unit_id"] = np.full(len(rows), unit_id, np.int32)
    return rec, object_rows, motion


def _provenance(req: RefineRequest, src: _Source, order: np.ndarray, cfg) -> dict:
    config = src.attrs["config"]
    rows = src.inputs.rows[order]
    earlier = config.get("origin_rows") if config.get("source") == SOURCE else None
    return {"source": SOURCE, "source_file": str(req.source.resolve()), "source_sha256": file_sha256(req.source),
            "source_plan_hash": str(src.attrs.get("plan_hash", "")),
            "round": int(config.get("round", 0) if config.get("source") == SOURCE else 0) + req.rounds,
            "rounds": req.rounds, "joints": req.joints, "hand_seed": req.seed, "six_axis": cfg.as_dict(),
            "synth": src.config, "source_rows": [int(r) for r in rows],
            "origin_rows": [int(earlier[r]) for r in rows] if earlier else [int(r) for r in rows]}


def run_refine(req: RefineRequest) -> dict:
    """Run (or resume) a refine job; returns the JSON summary."""
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.validation.config import SixAxisConfig
    from adfg_warp.validation.six_axis import simulation_batches

    t0 = time.perf_counter()
    if req.rounds < 1:
        raise ConfigError(f"--rounds {req.rounds}: need at least 1")
    if req.joints not in JOINT_MODES:
        raise ConfigError(f"--joints {req.joints!r}: choose from {', '.join(JOINT_MODES)}")
    if req.out.resolve() == req.source.resolve():
        raise ConfigError(f"--out {req.out}: is the source file; write the refined grasps to a new file")
    cfg = SixAxisConfig.from_dict(req.six_axis)
    cfg.check()
    if req.joints != "settled":
        press_of(cfg)  # refuses a squeeze without a press before any work
    src = _Source(req)
    batches = simulation_batches(src.inputs.grasp_object, cfg, req.device)
    config = _provenance(req, src, np.concatenate(batches), cfg)
    plan_hash = hashlib.sha256(json.dumps({k: v for k, v in config.items() if k != "source_file"}, sort_keys=True,
                                          default=str).encode()).hexdigest()[:16]
    attrs = src.attrs
    if req.out.exists() and not req.overwrite:
        store = GraspStore.open(req.out, write=True)
        if store.attrs().get("plan_hash") != plan_hash:
            raise ConfigError(f"{req.out}: was made by a different refine command, source or config; use another "
                              "--out, or --overwrite to start over")
    else:
        store = GraspStore.create(req.out, hand=attrs["hand"], hand_spec=attrs["hand_spec"],
                                  joint_names=attrs["joint_names"], dof_names=attrs["dof_names"],
                                  functional_fingers=attrs["functional_fingers"], loss_terms=attrs["loss_terms"],
                                  scale_count=int(attrs["scale_count"]), config=config, plan_hash=plan_hash,
                                  overwrite=req.overwrite)
    done = store.committed_units()
    total = len(src.inputs.rows)
    bar = tqdm(total=total, initial=sum(len(b) for u, b in enumerate(batches) if u in done), desc="refine",
               unit="grasp", disable=not req.progress)
    moved = {}
    try:
        for unit_id, chunk in enumerate(batches):
            if unit_id in done:
                continue
            rec, objects, motion = refine_unit(src, chunk, unit_id, req, cfg)
            store.commit_unit(unit_id, rec, objects, synthesized=np.asarray(rec["reject_mask"]))
            for r, (disp, rot) in motion.items():
                moved.setdefault(r, []).append(np.stack([disp, rot], axis=1))
            bar.update(len(chunk))
        store.mark_complete()
        accepted = int(np.count_nonzero(store.read_grasps(["accepted"])["accepted"]))
    finally:
        bar.close()
        store.close()  # the writer lock goes now, also when the run stops (the journal keeps what it committed)
    summary = {"out": str(req.out), "source": str(req.source), "grasps": total,
               "units_run": len(batches) - len(done), "accepted": accepted, "rounds": req.rounds,
               "joints": req.joints, "wall_s": round(time.perf_counter() - t0, 2)}
    for r, parts in moved.items():
        m = np.concatenate(parts)
        summary[f"settle_round{r}_mm_p50_p90"] = [round(1e3 * float(np.percentile(m[:, 0], p)), 1) for p in (50, 90)]
        summary[f"settle_round{r}_deg_p50_p90"] = [round(float(np.rad2deg(np.percentile(m[:, 1], p))), 1)
                                                   for p in (50, 90)]
    return summary


def grasp_records(spec, objects: Sequence[ObjectAsset], sizes: Sequence[float], q: np.ndarray,
                  grasp_entry: np.ndarray, finger: np.ndarray, option: np.ndarray, config: dict, device: str, *,
                  seed: int = 0, hand=None, bases=None) -> dict[str, np.ndarray]:
    """The ``/grasps`` record arrays of grasps ``q [B, 9 + dof]``: grasp ``b`` holds entry ``grasp_entry[b]``, the
    stored (unscaled) object ``objects[e]`` at OBB extent ``sizes[e]`` [m], as synthesis scales it
    (``ObjectAsset.scaled``, samples and SDF derived from the unscaled base); functional finger ``finger [B]`` and
    GF option ``option [B]`` (it picks the opposition patch); ``config``: the dataset's synthesis config, merged.
    ``seed``: the hand model's surface-sample seed (``synth --seed``; ``d_ip_surface`` depends on it). ``hand`` (a
    ``HandModel`` of ``spec`` and ``seed``) and ``bases`` (a ``BaseCache`` of ``config``): reused across calls when
    given (a job's units), built here otherwise."""
    from adfg_warp.hands.model import HandModel
    from adfg_warp.synthesis.batch import _records
    from adfg_warp.synthesis.context import SynthContext
    from adfg_warp.synthesis.init import InitialGrasps
    from adfg_warp.synthesis.optimize import AdamProgram, OptimizeResult
    from adfg_warp.synthesis.pipeline import BaseCache

    q = np.asarray(q, np.float32)
    entry = np.asarray(grasp_entry, np.int32)
    finger, option = np.asarray(finger, np.int32), np.asarray(option, np.int32)
    hand = HandModel.from_spec(spec, device, seed=seed) if hand is None else hand
    bases = BaseCache(config, device) if bases is None else bases  # the bases synthesis derives every scale from
    for base in objects:  # computed once per object (BaseCache.add is idempotent)
        bases.add(base)
    assets = [base.scaled(float(size)) for base, size in zip(objects, sizes, strict=True)]
    ctx = SynthContext.build(hand, spec, assets, config, device, bases=bases.lookup(assets))
    program = AdamProgram(ctx, q, entry, finger, option)
    batch = program.final_batch()
    result = OptimizeResult(program.q, program.energy, batch, np.ones(len(q), bool))
    return _records(ctx, InitialGrasps(q, finger, option), result)


def _refine(args: argparse.Namespace) -> dict:
    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device

    overrides = list(args.overrides)
    if args.collider is not None:  # as validate's flag: six_axis.collider, applied after --set
        overrides.append(f"six_axis.collider={args.collider}")
    six_axis = load_stage_config("validation", args.config, overrides)["six_axis"]
    req = RefineRequest(source=Path(args.file), out=Path(args.out), six_axis=six_axis,
                        device=resolve_device(args.device), rounds=args.rounds, joints=args.joints, seed=args.seed,
                        limit=args.limit, all_grasps=args.all, overwrite=args.overwrite,
                        progress=not (args.no_progress or args.json))
    summary = run_refine(req)
    if not args.json:
        print(f"{summary['out']}: {summary['grasps']} grasps refined ({summary['rounds']} round(s), joints "
              f"{summary['joints']}), {summary['accepted']} accepted; validate them with `adfg-warp validate "
              f"{summary['out']}`")
    return summary


def register(subparsers, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "refine", parents=[common],
        help="experimental: re-express a dataset's grasps where the test's closing leaves the object (measured: no "
             "more usable grasps, docs/validation.md)",
        description="Run the six-axis test's settle phase on a dataset's accepted grasps, re-express each settled "
                    "hand-object pose as a grasp (wrist in the object frame, settled joints), measure and filter it "
                    "with the synthesis code and write a new dataset (same schema; validate it as any other). "
                    "--config/--set change the validation config of the settle (six_axis.*); the filters are the "
                    "source dataset's.")
    p.add_argument("file", help="HDF5 dataset written by `adfg-warp synth` (or an earlier refine)")
    p.add_argument("--out", required=True, help="refined HDF5 dataset to write or resume")
    p.add_argument("--rounds", type=int, default=1, help="settle and re-express this many times (default: 1)")
    p.add_argument("--joints", default="settled", choices=JOINT_MODES,
                   help="joint angles of a refined grasp: where the fingers rested (default), those opened by the "
                        "squeeze's press, or opened and closed again to the object's surface")
    p.add_argument("--limit", type=int, default=None, help="refine only the first N accepted grasps")
    p.add_argument("--all", action="store_true", help="refine rejected grasps too (default: accepted only)")
    p.add_argument("--collider", default=None, metavar="mesh|sdf", help="contact model of the settle "
                   "(six_axis.collider); use the one the refined grasps will be validated with")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out instead of resuming")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (--json turns it off too)")
    p.set_defaults(handler=_refine)
