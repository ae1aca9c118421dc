"""Recording six-axis simulations as time-sampled USD stages: each simulated grasp's hand and object as they moved.

A recorded stage (Z-up, metres, ``record.fps`` time codes a second, frame ``k`` at time code ``k``) holds, per
simulated grasp (one Newton world), ``/World/grasp_<row>`` (``<row>``: the dataset row) placed side by side on a grid
(its ``xformOp:translate``, ``spacing`` apart) with

* ``hand``: a reference to the hand articulation (``usd_assets/<hand>.usda``, or the dataset's own hand written
  beside the stage), every link's ``xformOp:translate`` / ``xformOp:orient`` time-sampled with the link's Newton pose;
* ``object``: its ``xformOp:translate`` / ``xformOp:orient`` time-sampled with the object body's Newton pose, and
  ``object/mesh`` the simulated mesh (metres, at the grasp's scale) with its part colours, referenced from
  ``/Objects/<name>`` (one class prim per distinct object, not drawn itself);
* custom attributes ``adfg:row`` and, after the run, ``adfg:success``, ``adfg:funcSuccess`` (this simulation's
  verdicts, which need not be the dataset's stored ones).

Poses are in the simulation's frame: the wrist (palm) frame, where the hand's root is fixed at the origin and the
object starts at the inverse of the grasp's wrist pose. ``/World``'s ``adfg:time`` [s] is the simulation time of
each frame. The recorder is called every ``every`` physics steps (``every = round(1 / (fps · dt))``), so frame 0 is
the state after the first ``every`` steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adfg_warp.errors import ConfigError


@dataclass(frozen=True)
class RecordedGrasp:
    """One simulated world of a recording."""

    row: int
    """The grasp's dataset row."""
    object_name: str
    vertices: np.ndarray
    """The simulated object mesh [m] (at the grasp's scale), [V, 3]."""
    faces: np.ndarray
    """[F, 3] int."""
    labels: np.ndarray
    """Part label per face, [F]."""


class UsdRecorder:
    """Callable ``recorder(model, state, time)`` for :func:`~adfg_warp.validation.six_axis.validate_grasps`: keeps
    every body pose it is shown and writes the stage (module docstring) on :meth:`close`.

    ``grasps[w]`` describes world ``w`` of the recorded simulation (the first batch of ``validate_grasps``).
    """

    def __init__(self, path: str | Path, *, fps: int, dt: float, spec=None, hand_asset: Path | None = None,
                 grasps: list[RecordedGrasp] | None = None, spacing: float = 0.4):
        self.path = Path(path)
        self.fps = int(fps)
        self.every = max(1, int(round(1.0 / (self.fps * dt))))
        self.spec, self.hand_asset, self.grasps, self.spacing = spec, hand_asset, list(grasps or []), spacing
        self.frames = 0
        self.times: list[float] = []
        self.body_q: list[np.ndarray] = []
        self.bodies: np.ndarray | None = None  # [W, L + 1]: hand links in spec order, then the object body

    def __call__(self, model, state, time: float) -> None:
        if self.bodies is None:
            self.bodies = _world_bodies(model, self.spec.link_names, len(self.grasps))
        self.body_q.append(state.body_q.numpy().astype(np.float64))
        self.times.append(float(time))
        self.frames += 1

    def close(self, success: np.ndarray | None = None, func_success: np.ndarray | None = None) -> None:
        """Write the stage; ``success`` / ``func_success`` [W] (this simulation's verdicts) go on each grasp."""
        if self.bodies is None:
            return
        from pxr import Sdf, Usd, UsdGeom

        from adfg_warp.usd.grasp_stage import define_hand, define_object_mesh, new_grasp_stage, set_pose, stage_name

        self.path.parent.mkdir(parents=True, exist_ok=True)
        stage, world = new_grasp_stage(self.path, self.frames, per_second=self.fps)
        world.SetCustomDataByKey("adfg:recording", "six-axis test (adfg_warp/validation/record.py)")
        time_attr = world.CreateAttribute("adfg:time", Sdf.ValueTypeNames.Double)
        classes: dict[str, str] = {}
        columns = int(np.ceil(np.sqrt(len(self.grasps))))
        tracks = []
        for w, grasp in enumerate(self.grasps):
            if grasp.object_name not in classes:
                cls = f"/Objects/{stage_name(grasp.object_name)}_{len(classes)}"
                stage.CreateClassPrim(cls)
                define_object_mesh(stage, f"{cls}/mesh", grasp.vertices, grasp.faces, grasp.labels)
                classes[grasp.object_name] = cls
            root = f"/World/grasp_{grasp.row}"
            group = UsdGeom.Xform.Define(stage, root)
            group.AddTranslateOp().Set((self.spacing * (w % columns), self.spacing * (w // columns), 0.0))
            prim = group.GetPrim()
            prim.CreateAttribute("adfg:row", Sdf.ValueTypeNames.Int).Set(int(grasp.row))
            for name, value in (("adfg:success", success), ("adfg:funcSuccess", func_success)):
                if value is not None:
                    prim.CreateAttribute(name, Sdf.ValueTypeNames.Bool).Set(bool(value[w]))
            links = define_hand(stage, f"{root}/hand", self.hand_asset, self.spec)
            obj = UsdGeom.Xform.Define(stage, f"{root}/object")
            ops = [(p.GetAttribute("xformOp:translate"), p.GetAttribute("xformOp:orient")) for p in links]
            ops.append((obj.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble),
                        obj.AddOrientOp(UsdGeom.XformOp.PrecisionDouble)))
            stage.DefinePrim(f"{root}/object/mesh").GetReferences().AddInternalReference(
                f"{classes[grasp.object_name]}/mesh")
            tracks.append(ops)
        for frame, (t, q) in enumerate(zip(self.times, self.body_q)):
            code = Usd.TimeCode(frame)
            time_attr.Set(t, code)
            for w, ops in enumerate(tracks):
                for body, body_ops in zip(self.bodies[w], ops):
                    set_pose(body_ops, q[body, :3], q[body, 3:], code)
        stage.GetRootLayer().Save()
        self.bodies = None


def _world_bodies(model, link_names, worlds: int) -> np.ndarray:
    """Body indices ``[worlds, L + 1]`` of the Newton model: each world's hand links (by their USD path's last
    name, in ``link_names`` order), then its one body that is not a hand link (the object)."""
    labels = list(model.body_label)
    body_world = model.body_world.numpy()
    if int(model.world_count) != worlds:
        raise ConfigError(f"recording: the simulation has {model.world_count} worlds, the recorder was given "
                          f"{worlds} grasps")
    out = np.zeros((worlds, len(link_names) + 1), np.int64)
    for w in range(worlds):
        mine = np.flatnonzero(body_world == w)
        names = {labels[b].rsplit("/", 1)[-1]: b for b in mine if "/links/" in labels[b]}
        others = [b for b in mine if "/links/" not in labels[b]]
        if len(others) != 1 or set(link_names) - set(names):
            raise ConfigError(f"recording: world {w} does not hold the hand's links {list(link_names)} and one object "
                              "body; the Newton model's body labels changed")
        out[w, :-1] = [names[n] for n in link_names]
        out[w, -1] = others[0]
    return out


def recorder_for(path: str | Path, spec, assets, grasp_object: np.ndarray, rows: np.ndarray, *, fps: int,
                 dt: float) -> UsdRecorder:
    """The recorder of the grasps ``rows`` (dataset rows, in simulation order; ``assets[grasp_object[i]]`` the
    simulated object of grasp ``i``); writes the dataset's hand beside ``path`` when it is not the packaged one."""
    from adfg_warp.usd.grasp_stage import hand_asset

    path = Path(path)
    grasps = [RecordedGrasp(int(r), assets[o].name, assets[o].vertices, assets[o].faces,
                            assets[o].face_labels if assets[o].face_labels is not None
                            else np.zeros(len(assets[o].faces), np.int8))
              for r, o in zip(rows, grasp_object)]
    return UsdRecorder(path, fps=fps, dt=dt, spec=spec, hand_asset=hand_asset(spec, path.parent), grasps=grasps)


def check_one_batch(count: int, cfg, device: str) -> None:
    """A recording is one simulation: refuse more selected grasps than one batch holds."""
    size = cfg.batch_size(device)
    if count > size:
        raise ConfigError(f"--select picks {count} grasps to record; one recorded simulation holds at most {size} on "
                          f"{device} (six_axis.worlds_per_batch{'_cuda' if device != 'cpu' else ''}): select fewer")


def record_motion(path: str | Path, select: str | None, target: str | Path, *, include_rejected: bool = False,
                  device: str | None = None, config: str | None = None, overrides: list[str] | None = None) -> dict:
    """``dataset export --format usd --motion``: simulate the six-axis test of the selected grasps (``--select``, else
    the accepted ones, every row with ``include_rejected``) once, in one batch, with the validation config of
    ``config`` and ``overrides``, and write their motion to ``target``. Writes nothing into the dataset; returns the
    summary entries (stage, frames, rows, this simulation's success per row)."""
    from adfg_warp.config import load_stage_config
    from adfg_warp.device import resolve_device
    from adfg_warp.usd.grasp_stage import select_rows, view_selection
    from adfg_warp.validation.commands import load_validation_inputs, read_flags
    from adfg_warp.validation.six_axis import SixAxisConfig, simulation_batches, validate_grasps

    device = resolve_device(device)
    select = view_selection(select, include_rejected)
    cfg_all = load_stage_config("validation", config, overrides)
    cfg = SixAxisConfig.from_dict(cfg_all.get("six_axis"))
    rows = select_rows(select, read_flags(path))
    if len(rows) == 0:
        raise ConfigError(f"{path}: --select {select or 'accepted (the default)'} picks no grasp to record")
    check_one_batch(len(rows), cfg, device)
    inputs = load_validation_inputs(str(path), rows=rows, write=False)
    order = simulation_batches(inputs.grasp_object, cfg, device)[0]
    recorder = recorder_for(target, inputs.spec, inputs.assets, inputs.grasp_object[order], inputs.rows[order],
                            fps=int(cfg_all["record"]["fps"]), dt=cfg.dt)
    result = validate_grasps(inputs.spec, inputs.assets, inputs.q, inputs.grasp_object, cfg, device,
                             grasp_finger=inputs.grasp_finger, recorder=recorder)
    recorder.close(result.success[order], result.func_success[order])
    return {"motion": str(target), "motion_frames": recorder.frames,
            "motion_rows": [int(r) for r in inputs.rows[order]],
            "motion_success": [bool(s) for s in result.success[order]]}
