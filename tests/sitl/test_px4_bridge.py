"""``deckhand bridge --flavor px4`` arms and takes off unaided on real PX4 (SITL with SIH).

The production path: the bridge and ``deckhand sim platform`` as subprocesses, PX4 as the
vehicle on its offboard link, through either backend. The test follows the mission from the
preflight to the first leg (about 15-25 s of real time), reads PX4's true altitude from SIH's
ground-truth port, then stops the bridge with SIGTERM.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
from bridge_run import BridgeRun
from px4_sitl import Px4Sitl, platform_takeoff_point

from protocol.geodesy import flat_earth_offset

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(240)]

PX4_TAKEOFF = ["preflight", "arming", "takeoff", "climb_out", "offboard_prep", "offboard",
               "transit"]  # fmt: skip
BACKENDS = {
    "pymavlink": ("--backend", "pymavlink", "--mode", "offboard"),
    "mavsdk": ("--backend", "mavsdk", "--mode", "offboard"),
}


def await_state(run: BridgeRun, state: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while state not in run.states() and time.monotonic() < deadline:
        assert run.alive(), run.err()[-3000:]
        time.sleep(0.5)


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_the_bridge_arms_and_takes_off_unaided_on_px4(
    px4: Px4Sitl, tmp_path: Path, backend: str
) -> None:
    run = BridgeRun(tmp_path, px4.vehicle_url, *BACKENDS[backend])
    try:
        await_state(run, "transit", 120)
    finally:
        code = run.stop()
    err = run.err()
    assert run.states()[: len(PX4_TAKEOFF)] == PX4_TAKEOFF, err[-3000:]
    assert code == 0, err[-3000:]
    assert px4.truth is not None
    home_alt = platform_takeoff_point()[2]
    highest = max(s.alt_m for s in px4.truth.samples)
    assert highest > home_alt + 4.0, f"PX4 rose only to {highest:.2f} m (home {home_alt} m)"
    said = run.events("mission.info")
    assert "vehicle: Takeoff detected" in said, said


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_px4s_refusal_to_arm_is_alarmed_in_px4s_words(
    px4: Px4Sitl, tmp_path: Path, backend: str
) -> None:
    """PX4 made to want an arming authority that is not there (COM_ARM_AUTH_REQ 1) refuses
    every arm; the bridge records its words and the MAVLink result, and gives up (FAILED)."""
    px4.run("param", "set", "COM_ARM_AUTH_REQ", "1")
    run = BridgeRun(tmp_path, px4.vehicle_url, *BACKENDS[backend])
    try:
        await_state(run, "failed", 120)
        code = run.bridge.wait(timeout=60)  # over on the ground: the bridge stops by itself
    finally:
        run.stop()
    err, alarms = run.err(), run.events("mission.alarm")
    assert run.states()[-1] == "failed", err[-3000:]
    assert code == 1, err[-3000:]  # the bridge's exit status for a failed mission
    assert "vehicle: Arming denied: Resolve system health failures first" in alarms, alarms
    # pymavlink names PX4's result; MAVSDK calls TEMPORARILY_REJECTED "COMMAND_DENIED"
    word = "TEMPORARILY_REJECTED" if backend == "pymavlink" else "COMMAND_DENIED"
    assert any(a.startswith("vehicle refused: arm: ") and word in a for a in alarms), alarms
    assert any(a.startswith("vehicle: Arm auth:") for a in alarms), alarms
    assert px4.truth is not None
    home_alt = platform_takeoff_point()[2]
    assert max(s.alt_m for s in px4.truth.samples) < home_alt + 0.5


def test_the_platform_link_cut_in_flight_ends_in_a_hold_on_px4(
    px4: Px4Sitl, tmp_path: Path
) -> None:
    """The platform simulator stopped on the first leg: targets stale (climb), then missing for
    5 s (``--missing-action hold``, the default): HOLD, PX4 hovering in OFFBOARD on the held
    set-point, with no failsafe of its own."""
    run = BridgeRun(tmp_path, px4.vehicle_url, *BACKENDS["pymavlink"])
    try:
        await_state(run, "transit", 120)
        run.stop_platform()
        await_state(run, "hold", 30)
        time.sleep(4.0)  # a few seconds of the hold, to see PX4 hover (real time: PX4's clock)
    finally:
        code = run.stop()
    err, alarms = run.err(), run.events("mission.alarm")
    assert "hold" in run.states(), err[-3000:]
    assert code == 0, err[-3000:]
    assert any(a.startswith("targets missing") for a in alarms), alarms
    assert not any("Failsafe" in a for a in alarms), alarms
    assert px4.truth is not None
    last = px4.truth.samples[-1]
    before = next(s for s in reversed(px4.truth.samples) if s.t <= last.t - 2.0)
    north, east = flat_earth_offset(before.lat_deg, before.lon_deg, last.lat_deg, last.lon_deg)
    assert math.hypot(north, east) < 0.5, (before, last)  # hovering, not drifting off
    assert last.alt_m > platform_takeoff_point()[2] + 3.0, last
