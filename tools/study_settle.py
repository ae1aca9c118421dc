"""What moves the object while the fingers close (issue 15): the six-axis test's settle phase alone, per variant.

    python tools/study_settle.py FILE.h5 [--set six_axis.KEY=VALUE ...] [--limit N] [--detail]

Simulates the accepted grasps of ``FILE.h5`` (one simulation, CPU) through the settle phase only, with the given
overrides of ``configs/validation.yaml``, and prints one JSON line: the settle displacement [mm] and rotation [deg]
(median, p90, and how many grasps stay within ``max_settle_displacement`` / ``max_settle_rotation_deg``), the
displacement median after 1, 5, 25 and 50 steps (how fast the shove happens), and at the first step: hand bodies in
contact, deepest penetration [mm], summed contact force [N] and the imbalance ``|Σf| / Σ|f|`` of the contact forces
on the object (0: balanced; 1: every force pushes the same way), and the same at the last settle step (``settled_…``:
the squeeze's force once closed). The squeeze targets come from ``six_axis.squeeze`` (validation/squeeze.py), as in
the test. ``--detail`` adds one line per grasp, with the settle motion of the object's centre of mass in the wrist
(root link) frame, ``disp_root_mm``, and the hand links touching the object at the first and the last settle step,
``touch_first`` / ``touch_settled`` (where the closing takes the object, docs/validation.md).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_validation import _world_points  # noqa: E402  (body-frame contact points to world)

MARKS = (1, 5, 25, 50)


def _first_step_contacts(sim) -> list[dict]:
    """Per world: hand bodies touching the object with force > 0.01 N, deepest penetration [mm], Σ|f| [N] and the
    imbalance |Σf| / Σ|f| of the forces on the object (contact forces of the step just sampled)."""
    c = sim.contacts
    n = int(c.rigid_contact_count.numpy()[0])
    s0, s1 = c.rigid_contact_shape0.numpy()[:n], c.rigid_contact_shape1.numpy()[:n]
    force = sim.observables.contact_f.numpy()[:n, :3].astype(np.float64)
    local0, local1 = s0 % sim.shapes, s1 % sim.shapes
    obj0 = np.isin(local0, list(sim.obj_shape_set))
    obj1 = np.isin(local1, list(sim.obj_shape_set))
    on_obj = (s0 >= 0) & (s1 >= 0) & (obj0 ^ obj1)
    sign = np.where(obj1, 1.0, -1.0)  # force on shape1 (Newton's contact-force sign convention)
    body = sim.model.shape_body.numpy()
    bq = sim.state_0.body_q.numpy()
    p0 = _world_points(bq, body[np.maximum(s0, 0)], c.rigid_contact_point0.numpy()[:n])
    p1 = _world_points(bq, body[np.maximum(s1, 0)], c.rigid_contact_point1.numpy()[:n])
    depth = (c.rigid_contact_margin0.numpy()[:n] + c.rigid_contact_margin1.numpy()[:n]
             - np.einsum("ij,ij->i", c.rigid_contact_normal.numpy()[:n], p1 - p0))  # penetration [m], > 0 inside
    hand_shape = np.where(obj0, s1, s0)
    out = []
    for w in range(sim.W):
        mine = on_obj & (np.maximum(s0, 0) // sim.shapes == w)
        mag = np.linalg.norm(force[mine], axis=1)
        net = np.linalg.norm((sign[mine, None] * force[mine]).sum(axis=0))
        touching = sorted({int(b) for b, m in zip(body[hand_shape[mine]], mag) if m > 0.01})
        out.append({"bodies": len(touching), "contacts": int(mine.sum()), "touching": touching,
                    "deepest_mm": round(1e3 * float(depth[mine].max()), 2) if mine.any() else 0.0,
                    "force_n": round(float(mag.sum()), 1),
                    "imbalance": round(float(net / mag.sum()), 3) if mag.sum() > 0 else 0.0})
    return out


def _body_names(sim, hand) -> dict[int, str]:
    """Hand link name of every (global) body index of the simulation's worlds."""
    per_world = sim.model.body_count // sim.W
    local = {int(b): hand.link_names[lk] for lk, b in enumerate(np.asarray(sim.world.hand.link_body))}
    return {b: local[b % per_world] for b in range(sim.model.body_count) if b % per_world in local}


def _gate_squeeze(sim, hand) -> None:
    """Keep the squeeze only on flexion joints with a link at or beyond them that touches the object at t = 0
    (within the contact gap); every other joint's target is its grasp angle (a probe of a per-grasp squeeze)."""
    sim.collider.collide(sim.state_0)
    c = sim.contacts
    n = int(c.rigid_contact_count.numpy()[0])
    s0, s1 = c.rigid_contact_shape0.numpy()[:n], c.rigid_contact_shape1.numpy()[:n]
    obj0 = np.isin(s0 % sim.shapes, list(sim.obj_shape_set))
    obj1 = np.isin(s1 % sim.shapes, list(sim.obj_shape_set))
    on_obj = (s0 >= 0) & (s1 >= 0) & (obj0 ^ obj1)
    body = sim.model.shape_body.numpy()[np.where(obj0, s1, s0)[on_obj]]
    world = (np.maximum(s0, 0) // sim.shapes)[on_obj]
    per_world = sim.model.body_count // sim.W
    link_body = np.asarray(sim.world.hand.link_body)
    start = sim.model.joint_q.numpy().reshape(sim.W, -1)
    target = sim.control.joint_target_q.numpy().reshape(sim.W, -1).copy()
    coord = np.asarray(sim.world.hand.dof_coord)
    for w in range(sim.W):
        touching = {int(b) % per_world for b in body[world == w]}
        for d in range(len(coord)):
            links = [lk for lk in range(len(link_body)) if hand.link_dof[lk] == d]
            below = set(links)
            for lk in range(len(link_body)):  # links are in topological order: parents first
                if hand.link_parent[lk] in below:
                    below.add(lk)
            if not any(int(link_body[lk]) in touching for lk in below):
                target[w, coord[d]] = start[w, coord[d]]
    sim.control.joint_target_q.assign(target.reshape(-1).astype(np.float32))


def study(path: str, overrides: list[str], limit: int | None = None,
          contact_squeeze: bool = False) -> tuple[dict, list[dict]]:
    from adfg_warp.config import load_stage_config
    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.commands import load_validation_inputs
    from adfg_warp.validation.config import SixAxisConfig
    from adfg_warp.validation.readout import quat_angle
    from adfg_warp.validation.simulation import Simulation
    from adfg_warp.validation.squeeze import squeeze_object, squeeze_targets
    from adfg_warp.validation.world import functional_links, hand_stage, object_inputs

    with tempfile.TemporaryDirectory() as tmp:  # loading takes the writer lock: work on a copy
        copy = Path(tmp) / "grasps.h5"
        shutil.copy(path, copy)
        copy.chmod(0o644)
        inputs = load_validation_inputs(str(copy), limit=limit, write=False)
    cfg = SixAxisConfig.from_dict(load_stage_config("validation", None, overrides)["six_axis"])
    order = np.argsort(inputs.grasp_object, kind="stable")
    used = np.unique(inputs.grasp_object)
    hand = hand_arrays_from_spec(inputs.spec)
    q = np.asarray(inputs.q[order], np.float32)
    world_object = np.searchsorted(used, inputs.grasp_object[order])
    closed = squeeze_targets(inputs.spec, q, [squeeze_object(inputs.assets[o].vertices, inputs.assets[o].faces)
                                              for o in used], world_object, cfg)
    sim = Simulation(hand, hand_stage(hand, cfg), [object_inputs(inputs.assets[o], cfg) for o in used],
                     world_object, functional_links(inputs.spec, hand), q, cfg, "cpu", None, closed)
    if contact_squeeze:
        _gate_squeeze(sim, hand)
    com_start, quat_start = sim.object_pose()
    sim.advance(1, None)
    sim._step(True)  # step 2 samples the contact forces (the first contacts exist after one step)
    sim.step_count += 1
    sim.sim_time += cfg.dt
    first = _first_step_contacts(sim)
    at = {}
    for mark in MARKS:
        if sim.step_count < mark:
            sim.advance(mark - sim.step_count, None)
        at[mark] = np.linalg.norm(sim.object_pose()[0] - com_start, axis=1)
    sim.advance(cfg.settle_steps - 1 - sim.step_count, None)
    sim._step(True)  # the last settle step samples the settled contact forces
    sim.step_count += 1
    sim.sim_time += cfg.dt
    last = _first_step_contacts(sim)
    com, quat = sim.object_pose()
    disp = 1e3 * np.linalg.norm(com - com_start, axis=1)
    rot = np.rad2deg(quat_angle(quat_start, quat))
    within = (disp < 1e3 * cfg.max_settle_displacement) & (rot < cfg.max_settle_rotation_deg)
    first_keys = ("bodies", "deepest_mm", "force_n", "imbalance")
    summary = {"file": path, "set": overrides, "contact_squeeze": contact_squeeze, "grasps": sim.W,
               "disp_mm_p50": round(float(np.median(disp)), 1), "disp_mm_p90": round(float(np.percentile(disp, 90)), 1),
               "rot_deg_p50": round(float(np.median(rot)), 1), "rot_deg_p90": round(float(np.percentile(rot, 90)), 1),
               "within_bound": int(within.sum()),
               **{f"disp_mm_p50_step{m}": round(1e3 * float(np.median(at[m])), 2) for m in MARKS},
               **{f"first_{k}_p50": float(np.median([f[k] for f in first])) for k in first_keys},
               **{f"settled_{k}_p50": float(np.median([f[k] for f in last])) for k in first_keys}}
    names = _body_names(sim, hand)
    rows = [{"row": int(inputs.rows[order[w]]), "disp_mm": round(float(disp[w]), 1), "rot_deg": round(float(rot[w]), 1),
             "disp_root_mm": [round(1e3 * float(v), 1) for v in com[w] - com_start[w]],
             **{k: v for k, v in first[w].items() if k != "touching"},
             "touch_first": [names[b] for b in first[w]["touching"]],
             "touch_settled": [names[b] for b in last[w]["touching"]],
             **{f"settled_{k}": last[w][k] for k in first_keys}} for w in range(sim.W)]
    return summary, rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--detail", action="store_true")
    parser.add_argument("--contact-squeeze", action="store_true",
                        help="squeeze only joints with a link at or beyond them touching the object at t = 0")
    args = parser.parse_args(argv)
    summary, rows = study(args.file, args.set, args.limit, args.contact_squeeze)
    print(json.dumps(summary))
    for row in rows if args.detail else ():
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
