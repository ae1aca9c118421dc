"""Refactors change no result: a fresh CPU run of ``tools/make_reference.py``'s commands equals the stored reference
(``tests/data/reference.npz``, written before the issue-22 refactor) field by field, bit for bit.

New fields may appear in a dataset; every stored field must still be there with the same dtype, shape and bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from make_reference import run_commands, snapshot

REFERENCE = Path(__file__).resolve().parent / "data" / "reference.npz"


def test_fresh_run_is_bit_identical_to_reference(tmp_path):
    fresh = snapshot(run_commands(tmp_path))
    with np.load(REFERENCE) as ref:
        stored = {k: ref[k] for k in ref.files}
    assert len(stored) > 50
    missing = sorted(set(stored) - set(fresh))
    assert not missing, f"fields gone from the dataset: {missing}"
    differ = [k for k in sorted(stored)
              if stored[k].dtype != fresh[k].dtype or stored[k].shape != fresh[k].shape
              or stored[k].tobytes() != fresh[k].tobytes()]
    assert not differ, f"fields that changed: {differ}"
    assert stored["shadow/grasps/validated"].sum() == 3  # the validation part ran and is compared
