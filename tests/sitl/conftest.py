"""Tests against a real autopilot's SITL; the helpers are in this folder (put on the path here).

``px4`` is a running PX4 SITL instance (``px4_sitl.Px4Sitl``) with its home at the simulated
platform's take-off point, stopped and cleaned up after the test; skipped only where the
package is absent (``px4_sitl.px4_sitl_dir``).
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from px4_sitl import ENV_DIR, Px4Sitl, px4_sitl_dir

from sim_vehicle.platform.world import PlatformSim


def platform_takeoff_point() -> tuple[float, float, float]:
    """Where ``deckhand sim platform`` (default course) puts the helicopter's take-off point."""
    sim = PlatformSim()
    lat, lon = sim.latlon(*sim.takeoff_ne_m)
    return lat, lon, sim.geometry.ground_alt_m


@pytest.fixture
def px4(tmp_path: Path) -> Iterator[Px4Sitl]:
    package = px4_sitl_dir()
    if package is None:
        pytest.skip(f"no PX4 SITL package: set {ENV_DIR} or put shared/px4-sitl beside the clone")
    sitl = Px4Sitl(package, tmp_path)
    try:
        sitl.start(platform_takeoff_point())
        yield sitl
    finally:
        sitl.stop()
