"""ArduPilot's own traditional-helicopter SITL (``../shared/sitl/arducopter-heli``) and PX4's
SITL for tests.

``sitl(speedup=N)`` starts ArduPilot's (``sim_vehicle.sitl.launch.start``: from the test
process, in a scratch directory of the test, on an instance no other test holds, home at the
simulated platform's take-off point) and returns once its SERIAL0 listens; it is killed and
waited for after the test. A test skips, saying where it looked, only when the binary is
absent (``../shared/sitl`` beside the repository, or ``$DECKHAND_SITL_DIR``).

``px4`` is a running PX4 SITL instance (``px4_sitl.Px4Sitl``, in this folder) with its home at
the simulated platform's take-off point, stopped and cleaned up after the test; skipped only
where the package is absent (``px4_sitl.px4_sitl_dir``).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from sim_vehicle.sitl.launch import BINARY, Sitl, platform_home, start

sys.path.insert(0, str(Path(__file__).parent))

from px4_sitl import ENV_DIR, Px4Sitl, platform_takeoff_point, px4_sitl_dir

__all__ = ["Sitl", "platform_home"]


@pytest.fixture
def sitl(tmp_path: Path) -> Iterator[Callable[..., Sitl]]:
    """``sitl(speedup=5.0, home=platform_home())``: a fresh ArduPilot heli SITL."""
    if not BINARY.is_file():
        pytest.skip(f"ArduPilot SITL not found: no {BINARY} (set DECKHAND_SITL_DIR)")
    started: list[Sitl] = []

    def make(speedup: float = 5.0, home: tuple[float, float, float] | None = None) -> Sitl:
        s = start(tmp_path / f"sitl-{len(started)}", speedup, home)
        started.append(s)
        return s

    yield make
    for s in started:
        s.stop()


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
