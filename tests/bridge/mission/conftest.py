"""Fixtures for the mission tests; the closed test world is in mission_world.py."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from mission_world import World, make_world


@pytest.fixture
def world_factory() -> Callable[..., World]:
    """Build a world: ``world_factory(flavor="px4", turn_deg_s=3.0, missing_action="land")``."""
    return make_world
