"""The loss configuration reaches every synthesis run: ``--set`` of a weight or an option changes the grasps,
setting the packaged value changes nothing (not even the plan hash), and the dataset records what ran."""

from __future__ import annotations

import numpy as np
import pytest

from adfg_warp.cli import main
from adfg_warp.config import load_stage_config
from adfg_warp.dataset.store import GraspStore
from adfg_warp.energy import LossConfig, term_column
from adfg_warp.synthesis.pipeline import dataset_config


def _synth(tmp_path, name: str, *sets: str):
    out = tmp_path / f"{name}.h5"
    args = ["synth", "--out", str(out), "--category", "spray_bottle", "--scale-subset", "14", "--grasps", "2",
            "--steps", "6", "--keep-rejected", "--no-progress", "--json"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    store = GraspStore.open(out)
    return store.read_grasps(), store.attrs()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("loss_config")
    defaults = LossConfig.from_config(load_stage_config("synth"))
    same = [f"weights.lambda_fc={defaults.weights.lambda_fc}",
            f"loss_options.contact_query={defaults.options.contact_query}"]
    return {
        "base": _synth(tmp, "base"),
        "same": _synth(tmp, "same", *same),
        "weight": _synth(tmp, "weight", f"weights.lambda_fc={100 * defaults.weights.lambda_fc}"),
        "option": _synth(tmp, "option", "loss_options.contact_query=mesh"),
    }


def test_packaged_values_set_explicitly_change_nothing(runs):
    (base, base_attrs), (same, same_attrs) = runs["base"], runs["same"]
    for key in base:
        np.testing.assert_array_equal(base[key], same[key], err_msg=key)
    assert same_attrs["plan_hash"] == base_attrs["plan_hash"]


def test_a_changed_weight_changes_the_run(runs):
    (base, base_attrs), (weight, attrs) = runs["base"], runs["weight"]
    assert not np.array_equal(base["q"], weight["q"])
    fc = term_column("fc")
    # the stored loss terms are weighted with the run's weights: 100× lambda_fc, L_FC of the same order
    assert np.median(weight["loss_terms"][:, fc] / base["loss_terms"][:, fc]) > 10
    assert attrs["config"]["weights"]["lambda_fc"] == 100 * base_attrs["config"]["weights"]["lambda_fc"]


def test_a_changed_option_changes_the_run_and_is_recorded(runs):
    (base, base_attrs), (option, attrs) = runs["base"], runs["option"]
    assert not np.array_equal(base["q"], option["q"])
    assert attrs["config"]["loss_options"]["contact_query"] == "mesh"
    assert "loss_options" not in base_attrs["config"]  # at the packaged defaults: as datasets made before
    assert attrs["plan_hash"] != base_attrs["plan_hash"]


def test_dataset_config_drops_only_default_options():
    cfg = load_stage_config("synth")
    assert "loss_options" not in dataset_config(cfg) and dataset_config(cfg)["weights"] == cfg["weights"]
    changed = load_stage_config("synth", None, ["loss_options.fc_eps=1.0e-5"])
    assert dataset_config(changed) == {k: v for k, v in changed.items() if k != "release"}  # release: at defaults
