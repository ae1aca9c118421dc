"""Agreement of two six-axis validations of the same grasps: ``python tools/compare_validation.py A.h5 B.h5``.

For example the CPU and a GPU validating copies of one dataset, or the full mesh and a decimated collider
(``--set six_axis.collider_max_faces=5000``). The two files must hold the same grasps (same ``q`` rows). Prints one
JSON line: grasps validated in both, success and functional-success rates of each, how many verdicts agree, and the
largest difference of the per-phase displacement and rotation (and, where both files store it, how many verdicts
without the settle bound of issue 15 agree: ``success_unbounded_agree``). A file validated before issue 15 stores
the unbounded verdict as ``valid_success``: compare it with a run made with the settle bound lifted (``--set
six_axis.max_settle_displacement=1e9 --set six_axis.max_settle_rotation_deg=1e9``).

``--detail`` adds one JSON line per disagreeing grasp (row, category, scale index, accepted, each file's first
failed phase, largest displacement [mm] and rotation [deg] over the phases, functional force [N]) and the agreement
per category and per range of 5 scale indices, so a collider A/B says where and in which phase the verdicts part.
``--contacts R1,R2,... --colliders mesh,sdf`` simulates those rows of A with each collider and prints, per grasp and
collider, the contacts at the end of settling (live rows, rows carrying force, deepest penetration, summed contact
force, functional force) and the displacement after each phase. ``--select ROWS`` (``adfg-warp validate --select``
syntax, read from A) compares only those rows: two copies of a validated dataset that ran ``validate --select ROWS
--redo`` still hold the old verdicts elsewhere.

    python tools/compare_validation.py MESH.h5 SDF.h5 --detail
    python tools/compare_validation.py BASE.h5 FAST.h5 --detail --select 4,8,15,16
    python tools/compare_validation.py MESH.h5 SDF.h5 --contacts 12,57 --colliders mesh,sdf
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def _rows(path: str, select: str | None) -> np.ndarray | None:
    """Rows [N] bool of ``path`` picked by ``select`` (``validate --select`` syntax), or None (every row)."""
    if select is None:
        return None
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.usd.grasp_stage import select_rows

    g = GraspStore.open(path).read_grasps(["accepted", "validated", "valid_success"])
    mask = np.zeros(len(g["accepted"]), bool)
    mask[select_rows(select, g)] = True
    return mask


def compare(path_a: str, path_b: str, select: str | None = None) -> dict:
    """Agreement of the two files' verdicts on the grasps validated in both (and among ``select``'s rows)."""
    from adfg_warp.dataset.store import GraspStore
    from adfg_warp.errors import DatasetError

    fields = ["q", "validated", "valid_success", "valid_func_success", "valid_displacement", "valid_rotation",
              "valid_func_force"]
    a = GraspStore.open(path_a).read_grasps(fields)
    b = GraspStore.open(path_b).read_grasps(fields)
    if not np.array_equal(a["q"], b["q"]):
        raise DatasetError(f"{path_a} and {path_b} do not hold the same grasps (field /grasps/q differs): compare two "
                           "validations of copies of one dataset")
    both = a["validated"] & b["validated"]
    rows = _rows(path_a, select)
    if rows is not None:
        both &= rows
    n = int(both.sum())
    if n == 0:
        raise DatasetError(f"{path_a} and {path_b}: no grasp is validated in both (run `adfg-warp validate` on each)")

    def rate(d, key):
        return round(float(d[key][both].mean()), 4)

    extra = {}
    try:  # files validated since issue 15 also store SR without the settle bound
        ua = GraspStore.open(path_a).read_grasps(["valid_success_unbounded"])["valid_success_unbounded"]
        ub = GraspStore.open(path_b).read_grasps(["valid_success_unbounded"])["valid_success_unbounded"]
        extra["success_unbounded_agree"] = int((ua == ub)[both].sum())
    except DatasetError:
        pass
    return {
        "a": path_a, "b": path_b, "validated_both": n, **extra,
        "success_a": rate(a, "valid_success"), "success_b": rate(b, "valid_success"),
        "func_success_a": rate(a, "valid_func_success"), "func_success_b": rate(b, "valid_func_success"),
        "success_agree": int((a["valid_success"] == b["valid_success"])[both].sum()),
        "func_success_agree": int((a["valid_func_success"] == b["valid_func_success"])[both].sum()),
        "max_abs_displacement_diff_m": round(float(np.abs(a["valid_displacement"]
                                                          - b["valid_displacement"])[both].max()), 6),
        "max_abs_rotation_diff_rad": round(float(np.abs(a["valid_rotation"] - b["valid_rotation"])[both].max()), 6),
    }


PHASES = ("+x", "-x", "+y", "-y", "+z", "-z")
SCALE_BIN = 5
"""Scale indices per range in ``--detail``'s agreement per scale range."""


def _first_failed(disp: np.ndarray, rot: np.ndarray, max_disp: float, max_rot: float) -> str:
    held = (disp < max_disp) & (rot < max_rot)
    return "held" if held.all() else PHASES[int(np.argmin(held))]


def disagreements(path_a: str, path_b: str, max_disp: float = 0.02, max_rot_deg: float = 15.0,
                  select: str | None = None) -> list[dict]:
    """One entry per grasp validated in both files whose success or functional-success verdicts differ, and one
    ``{"category": ..., "n": ..., "success_agree": ..., "func_success_agree": ...}`` entry per object category, then
    one ``{"scales": "0-4", ...}`` entry per range of :data:`SCALE_BIN` scale indices."""
    from adfg_warp.dataset.store import GraspStore

    fields = ["validated", "valid_success", "valid_func_success", "valid_displacement", "valid_rotation",
              "valid_func_force", "object_index", "scale_index", "accepted"]
    store = GraspStore.open(path_a)
    a = store.read_grasps(fields)
    b = GraspStore.open(path_b).read_grasps(fields)
    category = np.asarray(store.read_objects()["category"]).astype(str)[a["object_index"]]
    both = a["validated"].astype(bool) & b["validated"].astype(bool)
    rows = _rows(path_a, select)
    if rows is not None:
        both &= rows
    sr = a["valid_success"] != b["valid_success"]
    srf = a["valid_func_success"] != b["valid_func_success"]
    rot = np.deg2rad(max_rot_deg)
    out = []
    for r in np.flatnonzero(both & (sr | srf)):
        entry = {"row": int(r), "category": str(category[r]), "scale_index": int(a["scale_index"][r]),
                 "accepted": bool(a["accepted"][r]), "differs": ("success " if sr[r] else "") + ("func" if srf[r]
                                                                                               else "")}
        for key, d in (("a", a), ("b", b)):
            disp, rr = d["valid_displacement"][r], d["valid_rotation"][r]
            entry[key] = {"success": bool(d["valid_success"][r]), "func": bool(d["valid_func_success"][r]),
                          "failed": _first_failed(disp, rr, max_disp, rot),
                          "max_disp_mm": round(1e3 * float(np.max(disp)), 1),
                          "max_rot_deg": round(float(np.rad2deg(np.max(rr))), 1),
                          "func_force_n": round(float(d["valid_func_force"][r]), 2)}
        out.append(entry)
    for c in sorted(set(category[both])):
        sel = both & (category == c)
        out.append({"category": c, "n": int(sel.sum()), "success_agree": int((~sr & sel).sum()),
                    "func_success_agree": int((~srf & sel).sum())})
    scale = a["scale_index"]
    top = int(scale[both].max()) + 1 if both.any() else 0
    ranges = [(f"{lo}-{lo + SCALE_BIN - 1}", both & (scale >= lo) & (scale < lo + SCALE_BIN))
              for lo in range(0, top, SCALE_BIN)] + [("none", both & (scale < 0))]  # −1: no scale index stored
    for name, sel in ranges:
        if sel.any():
            out.append({"scales": name, "n": int(sel.sum()), "success_agree": int((~sr & sel).sum()),
                        "func_success_agree": int((~srf & sel).sum())})
    return out


def settle_contacts(path: str, rows: list[int], colliders: list[str], overrides: list[str] = ()) -> list[dict]:
    """Simulate grasps ``rows`` of ``path`` (one simulation of len(rows) worlds per collider) and report each world's
    contacts at the end of the settle phase and its displacement [mm] after each push phase. The functional force
    is sampled as in the test but over ``settle_steps − 1`` steps (the last one samples the contacts read here)."""
    import shutil
    import tempfile

    from adfg_warp.config import load_stage_config
    from adfg_warp.rotations import quat_to_matrix
    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.commands import load_validation_inputs
    from adfg_warp.validation.config import AXES, SixAxisConfig
    from adfg_warp.validation.readout import grasp_func_force
    from adfg_warp.validation.simulation import Simulation
    from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

    with tempfile.TemporaryDirectory() as tmp:  # the input may be read-only; loading takes the writer lock
        copy = Path(tmp) / "grasps.h5"
        shutil.copy(path, copy)
        copy.chmod(0o644)
        inputs = load_validation_inputs(str(copy), all_grasps=True)
    pick = np.searchsorted(inputs.rows, rows)
    if np.any(pick >= len(inputs.rows)) or np.any(inputs.rows[np.minimum(pick, len(inputs.rows) - 1)] != rows):
        raise SystemExit(f"{path}: rows {rows} are not all grasps of the file")
    order = pick[np.argsort(inputs.grasp_object[pick], kind="stable")]
    used = np.unique(inputs.grasp_object[order])
    hand = hand_arrays_from_spec(inputs.spec)
    out = []
    for name in colliders:
        cfg = SixAxisConfig.from_dict(load_stage_config("validation", None, [*overrides, f"six_axis.collider={name}"])[
            "six_axis"])
        sim = Simulation(hand, hand_stage(hand, cfg), [object_inputs(inputs.assets[o], cfg) for o in used],
                         np.searchsorted(used, inputs.grasp_object[order]), functional_links(inputs.spec, hand),
                         inputs.q[order], cfg, "cpu", None)
        func = sim.advance(cfg.settle_steps - 1, None, sample_func=True)
        sim._step(True)  # the last settle step samples the contact forces of the contacts read below
        c, W = sim.contacts, sim.W
        n = int(c.rigid_contact_count.numpy()[0])
        s0 = c.rigid_contact_shape0.numpy()[:n]
        live = (s0 >= 0) & (c.rigid_contact_shape1.numpy()[:n] >= 0)
        bq = sim.state_0.body_q.numpy()
        body = sim.model.shape_body.numpy()
        p0 = _world_points(bq, body[np.maximum(s0, 0)], c.rigid_contact_point0.numpy()[:n])
        p1 = _world_points(bq, body[np.maximum(c.rigid_contact_shape1.numpy()[:n], 0)],
                           c.rigid_contact_point1.numpy()[:n])
        sep = (np.einsum("ij,ij->i", c.rigid_contact_normal.numpy()[:n], p1 - p0) - c.rigid_contact_margin0.numpy()[:n]
               - c.rigid_contact_margin1.numpy()[:n])
        force = np.linalg.norm(sim.observables.contact_f.numpy()[:n, :3], axis=1)
        world = np.where(live, s0 // sim.shapes, -1)
        ff = grasp_func_force(func, inputs.grasp_finger[order], len(sim.func_links))
        com0, quat0 = sim.object_pose()
        R0 = quat_to_matrix(quat0)
        disp = np.zeros((W, len(AXES)))
        for k, axis in enumerate(AXES):
            sim.advance(cfg.phase_steps, (cfg.force * np.einsum("wij,j->wi", R0, axis)).astype(np.float32))
            disp[:, k] = np.linalg.norm(sim.object_pose()[0] - com0, axis=1)
        for w in range(W):
            mine = world == w
            out.append({"row": int(inputs.rows[order[w]]), "collider": name, "live_contacts": int(mine.sum()),
                        "force_contacts": int((mine & (force > 0.01)).sum()),
                        "deepest_mm": round(-1e3 * float(sep[mine].min()), 2) if mine.any() else 0.0,
                        "contact_force_n": round(float(force[mine].sum()), 1), "func_force_n": round(float(ff[w]), 2),
                        "disp_mm": [round(1e3 * d, 1) for d in disp[w]]})
    return out


def _world_points(body_q: np.ndarray, body: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Body-frame points [N, 3] of bodies ``body [N]`` (−1: world) in world coordinates."""
    from adfg_warp.rotations import quat_to_matrix

    q = np.where(body[:, None] >= 0, body_q[np.maximum(body, 0)], np.array([0, 0, 0, 0, 0, 0, 1.0]))
    return q[:, :3] + np.einsum("nij,nj->ni", quat_to_matrix(q[:, 3:].astype(np.float64)), local)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", help="dataset validated one way")
    parser.add_argument("b", help="a copy of it validated another way")
    parser.add_argument("--detail", action="store_true",
                        help="also one line per disagreeing grasp and the agreement per category")
    parser.add_argument("--select", default=None, metavar="ROWS",
                        help="compare only these rows (as `adfg-warp validate --select`: 0:10,42 and/or accepted, "
                             "validated, success, read from A), e.g. the rows two --select runs validated")
    parser.add_argument("--contacts", default="", metavar="ROWS",
                        help="also simulate these rows of A (comma-separated) and print their settle contacts")
    parser.add_argument("--colliders", default="mesh,sdf", help="colliders for --contacts")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="six_axis overrides for --contacts")
    args = parser.parse_args(argv)
    from adfg_warp.errors import AdfgError

    try:
        print(json.dumps(compare(args.a, args.b, args.select)))
        if args.detail:
            for entry in disagreements(args.a, args.b, select=args.select):
                print(json.dumps(entry))
        if args.contacts:
            rows = [int(r) for r in args.contacts.split(",") if r]
            for entry in settle_contacts(args.a, rows, args.colliders.split(","), args.overrides):
                print(json.dumps(entry), flush=True)
    except AdfgError as exc:
        print(f"compare_validation: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
