"""tools/compare_validation.py --select: only the chosen rows are compared (stores written directly, no
simulation)."""

from __future__ import annotations

import json

import numpy as np
from test_sdf_tools import _validated


def test_select_compares_only_those_rows(tmp_path, capsys):
    import compare_validation  # tools/ is on pytest's pythonpath

    held = np.full(6, 0.001)
    lost = np.full(6, 0.1)
    a, b = tmp_path / "base.h5", tmp_path / "fast.h5"
    _validated(a, [True, True], [held, held], np.array([3.0, 3.0]))
    _validated(b, [True, False], [held, lost], np.array([3.0, 3.0]))  # row 1 differs
    assert compare_validation.main([str(a), str(b), "--detail", "--select", "0"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.strip().splitlines()]
    assert lines[0]["validated_both"] == 1 and lines[0]["success_agree"] == 1
    assert not [e for e in lines[1:] if "row" in e]
    assert compare_validation.main([str(a), str(b), "--detail", "--select", "0:2"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.strip().splitlines()]
    assert lines[0]["validated_both"] == 2 and lines[0]["success_agree"] == 1
    assert [e["row"] for e in lines[1:] if "row" in e] == [1]
    assert compare_validation.main([str(a), str(b), "--select", "nonsense"]) == 2  # one clear error
