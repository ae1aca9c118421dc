"""Fixtures of the hands tests: built-in specs."""

from __future__ import annotations

import pytest

from adfg_warp.hands.spec import HandSpec, load_hand_spec


@pytest.fixture(scope="session")
def shadow_spec() -> HandSpec:
    return load_hand_spec("shadow")


@pytest.fixture(scope="session")
def allegro_spec() -> HandSpec:
    return load_hand_spec("allegro")
