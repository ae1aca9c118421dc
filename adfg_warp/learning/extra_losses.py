"""Optional training terms from the Warp grasp energy (off by default): penetration and the part Chamfer terms.

Both build one :class:`~adfg_warp.objects.model.ObjectModel` over every (object, scale) entry of the training rows
(the stored mesh × the grasp's scale factor, as ``validate`` scales it) and look a batch row's entry up by its
(object, scale factor).

- :class:`Penetration` (``train.penetration_weight``): mean depth [m] of the predicted hand surface points inside
  their object, from the grid SDF (``energy.torch_ops.grid_sdf``).
- :class:`PartChamfer` (``train.part_chamfer_weight``): the synthesis energy's functional and grasp Chamfer terms
  (L_F of the category's functional finger + L_G, unit weights, [m²]) through ``energy.torch_ops.TorchGraspEnergy``.
"""

from __future__ import annotations

import numpy as np
import torch

from adfg_warp.config import load_stage_config
from adfg_warp.learning.data import GraspData
from adfg_warp.objects.asset import ObjectAsset


class _Entries:
    """The (object, scale) entries of training rows and their ObjectModel."""

    def __init__(self, data: GraspData, rows: np.ndarray, device: str, *, affordance_points: int):
        from adfg_warp.objects.model import ObjectModel

        keys = sorted({(int(data.cloud[r]), float(data.scale_factor[r])) for r in rows})
        self.entry = {k: i for i, k in enumerate(keys)}
        self.assets = []
        for c, factor in keys:
            v, f, lab, category, name = data.meshes[c]
            self.assets.append(ObjectAsset(name=name, category=category, vertices=np.asarray(v, np.float64) * factor,
                                           faces=np.asarray(f, np.int64), face_labels=np.asarray(lab, np.int8)))
        oc = load_stage_config("synth")["objects"]
        self.objects = ObjectModel.build(self.assets, device, point_count=int(oc["point_count"]),
                                         sdf_res=int(oc["sdf_res"]), affordance_point_count=affordance_points)
        self.data = data

    def of(self, rows: np.ndarray | torch.Tensor) -> np.ndarray:
        """The entry of each of the :class:`GraspData` rows ``rows [B]`` (host array, or tensor: read back)."""
        d = self.data
        return np.array([self.entry[(int(d.cloud[r]), float(d.scale_factor[r]))] for r in rows.tolist()], np.int32)


class Penetration:
    """Mean depth [m] per row of hand points ``[B, P, 3]`` inside their object (see the module docstring)."""

    def __init__(self, data: GraspData, rows: np.ndarray, device: str):
        self.entries = _Entries(data, rows, device, affordance_points=0)

    def __call__(self, rows: np.ndarray | torch.Tensor, hand: torch.Tensor) -> torch.Tensor:
        from adfg_warp.energy.torch_ops import grid_sdf

        idx = torch.as_tensor(self.entries.of(rows), device=hand.device)
        sdf = grid_sdf(self.entries.objects, idx, hand)
        return torch.relu(-sdf).mean(dim=1)


class PartChamfer:
    """L_F + L_G [m²] per row of predicted grasps ``q [B, 9+dof]`` (see the module docstring); ``batch``: the fixed
    number of rows per call (this process's share of the global batch)."""

    def __init__(self, data: GraspData, rows: np.ndarray, device: str, spec, batch: int, *, hand_points: int,
                 seed: int):
        from adfg_warp.energy import GraspEnergy, HandGeometry, LossWeights
        from adfg_warp.energy.torch_ops import TorchGraspEnergy
        from adfg_warp.hands.model import HandModel, build_host_arrays
        from adfg_warp.hands.torch_fk import TorchHandFK
        from adfg_warp.objects.categories import load_category

        oc = load_stage_config("synth")["objects"]
        self.entries = _Entries(data, rows, device, affordance_points=int(oc["affordance_points"]))
        hand = HandModel.from_spec(spec, device, point_count=hand_points, seed=seed)
        weights = LossWeights(lambda_f=1.0, lambda_g=1.0, lambda_fc=0.0, lambda_contact=0.0, lambda_ip=0.0,
                              lambda_pen=0.0, lambda_sp=0.0)
        self.energy = TorchGraspEnergy(GraspEnergy(self.entries.objects, HandGeometry.from_hand_model(hand, device),
                                                   batch, weights=weights), check=False)
        self.fk = TorchHandFK(build_host_arrays(spec, point_count=hand_points, seed=seed), batched=True).to(device)
        fingers = list(hand.functional_fingers)
        self.finger = np.array([fingers.index(load_category(a.category).functional_finger)
                                for a in self.entries.assets], np.int32)
        self.columns = [self.energy.term_names.index("func"), self.energy.term_names.index("grasp")]

    def __call__(self, rows: np.ndarray | torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        from adfg_warp.rotations import matrix_to_quat

        idx = self.entries.of(rows)
        pos, rot = self.fk(q)
        quat = torch.as_tensor(matrix_to_quat(rot.detach().cpu().numpy()), dtype=q.dtype, device=q.device)
        links = torch.cat([pos.detach(), quat], dim=-1)  # read by the primitive terms only, which are off here
        surface = self.fk.points("surface", pos, rot)[0]
        anchor_func = self.fk.points("anchor_func", pos, rot)[0]
        anchor_grasp = self.fk.points("anchor_grasp", pos, rot)[0]
        contact = self.fk.points("contact", pos, rot)[0]
        dev = q.device
        energy = self.energy(torch.as_tensor(idx, device=dev), surface, links, anchor_func, anchor_grasp, contact,
                             torch.as_tensor(self.finger[idx], device=dev))
        return energy[:, self.columns].sum(dim=1)
