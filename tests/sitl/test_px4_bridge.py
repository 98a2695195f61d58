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
from px4_sitl import GroundTruth, Px4Sitl, Truth, platform_takeoff_point

from protocol.geodesy import flat_earth_offset

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(240)]

PX4_TAKEOFF = ["preflight", "arming", "takeoff", "climb_out", "offboard_prep", "offboard",
               "transit"]  # fmt: skip
BACKENDS = {
    "pymavlink": ("--backend", "pymavlink", "--mode", "offboard"),
    "mavsdk": ("--backend", "mavsdk", "--mode", "offboard"),
}


#: A hover: PX4's true position within HOVER_M of one spot for HOVER_S seconds.
HOVER_M, HOVER_S = 0.3, 2.0
#: How far from where the HOLD began PX4 may hover: braking from a leg's 2-3 m/s.
HOLD_REACH_M = 3.0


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


def hover_after(truth: GroundTruth, since: float, timeout_s: float) -> tuple[Truth, float] | None:
    """The first moment after ``since`` that PX4 has stayed within ``HOVER_M`` of one spot for
    ``HOVER_S`` (its truth), and how far it moved in that window; None if not within the time."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        window = [s for s in truth.samples if s.t >= since]
        if window and window[-1].t - window[0].t >= HOVER_S:
            last = window[-1]
            recent = [s for s in window if s.t >= last.t - HOVER_S]
            moved = max(_apart(s, last) for s in recent)
            if moved < HOVER_M:
                return last, moved
        time.sleep(0.2)
    return None


def _apart(a: Truth, b: Truth) -> float:
    north, east = flat_earth_offset(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
    return math.hypot(north, east)


def test_the_platform_link_cut_in_flight_ends_in_a_hold_on_px4(
    px4: Px4Sitl, tmp_path: Path
) -> None:
    """The platform simulator stopped on the first leg: targets stale (climb), then missing for
    5 s (``--missing-action hold``, the default): HOLD, PX4 hovering in OFFBOARD on the held
    set-point (the place the HOLD began: PX4 brakes from the leg's speed and comes back to it),
    with no failsafe of its own."""
    run = BridgeRun(tmp_path, px4.vehicle_url, *BACKENDS["pymavlink"])
    assert px4.truth is not None
    try:
        await_state(run, "transit", 120)
        run.stop_platform()
        await_state(run, "hold", 30)
        at_hold = px4.truth.latest
        assert at_hold is not None
        # real time: PX4's clock; the hover is awaited, however long the braking takes here
        hover = hover_after(px4.truth, at_hold.t, timeout_s=30.0)
    finally:
        code = run.stop()
    err, alarms = run.err(), run.events("mission.alarm")
    assert "hold" in run.states(), err[-3000:]
    assert code == 0, err[-3000:]
    assert any(a.startswith("targets missing") for a in alarms), alarms
    assert not any("Failsafe" in a for a in alarms), alarms
    assert hover is not None, "PX4 did not settle in the hold within 30 s"
    spot, moved = hover
    # the hold's spot is where the HOLD began, give or take the braking from the leg's speed
    assert _apart(spot, at_hold) < HOLD_REACH_M, (at_hold, spot, moved)
    assert spot.alt_m > platform_takeoff_point()[2] + 3.0, spot
