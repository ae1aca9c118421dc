"""The static data of one synthesis batch (:class:`SynthContext`): hand, objects on the device, per-object axes,
functional fingers and the loss configuration. Built once per batch; initialization, optimization and the records
only read it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adfg_warp.energy import HandGeometry, LossConfig
from adfg_warp.errors import ConfigError
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import HandSpec
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.categories import load_category
from adfg_warp.objects.frame import face_areas_normals, part_axes
from adfg_warp.objects.model import ObjectModel


@dataclass
class SynthContext:
    """Static data of one synthesis batch: hand, objects on the device, per-object axes and functional finger."""

    hand: HandModel
    spec: HandSpec
    geometry: HandGeometry
    objects: ObjectModel
    assets: list[ObjectAsset]
    config: dict
    """The merged synthesis config (configs/synth.yaml + user file + overrides + the hand's section)."""
    loss: LossConfig
    """Weights and options of the energy, from ``config`` (sections ``weights`` and ``loss_options``)."""
    device: str
    object_gf: np.ndarray
    """Object GF axes [O, 3] (grasping-part centroid → functional-part centroid, unit)."""
    object_fa: np.ndarray
    """Object FA axes [O, 3] (mean inward normal of the functional part, unit)."""
    object_func_centre: np.ndarray
    """Functional-part centroids [O, 3] [m]."""
    object_grasp_centre: np.ndarray
    """Grasping-part centroids [O, 3] [m]."""
    object_finger: np.ndarray
    """Functional finger index (into ``hand.functional_fingers``) per object [O]."""

    @classmethod
    def build(cls, hand: HandModel, spec: HandSpec, assets: list[ObjectAsset], config: dict, device: str, *,
              bases: list | None = None):
        """Build the device data; ``bases`` (optional, per asset) are the assets' ObjectBase (see ObjectModel)."""
        loss = LossConfig.from_config(config)
        oc = config["objects"]
        objects = ObjectModel.build(assets, device, point_count=int(oc["point_count"]), sdf_res=int(oc["sdf_res"]),
                                    affordance_point_count=int(oc["affordance_points"]), bases=bases)
        gf, fa, centre, gcentre, finger = [], [], [], [], []
        for o, asset in enumerate(assets):
            base = bases[o] if bases is not None else None
            if base is not None and base.axes is not None:
                factor = float(asset.meta.get("scale_factor", 1.0))
                g, f, c_func, c_grasp = base.axes
                c_func, c_grasp = c_func * factor, c_grasp * factor
            else:
                g, f = part_axes(asset)
                areas, _, centroids = face_areas_normals(asset.vertices, asset.faces)
                func = asset.face_labels == PartLabel.FUNCTIONAL
                grasp = asset.face_labels == PartLabel.GRASP
                c_func = np.average(centroids[func], axis=0, weights=areas[func])
                c_grasp = np.average(centroids[grasp], axis=0, weights=areas[grasp])
            gf.append(g)
            fa.append(f)
            centre.append(c_func)
            gcentre.append(c_grasp)
            name = load_category(asset.category).functional_finger
            if name not in hand.functional_fingers:
                raise ConfigError(f"category {asset.category!r} wants functional finger {name!r}, which hand "
                                  f"{spec.name!r} does not define (it has {', '.join(hand.functional_fingers)})")
            finger.append(hand.functional_fingers.index(name))
        return cls(hand=hand, spec=spec, geometry=HandGeometry.from_hand_model(hand, device), objects=objects,
                   assets=assets, config=config, loss=loss, device=device, object_gf=np.array(gf),
                   object_fa=np.array(fa), object_func_centre=np.array(centre),
                   object_grasp_centre=np.array(gcentre), object_finger=np.array(finger, np.int32))
