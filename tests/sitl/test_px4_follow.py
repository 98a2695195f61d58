"""``deckhand bridge --flavor px4 --mode follow`` on real PX4 (SITL with SIH): AUTO.FOLLOW_TARGET
fed FOLLOW_TARGET flies to the task's point.

The production path (``BridgeRun``: the bridge and ``deckhand sim platform`` as subprocesses).
What PX4 holds and does is read from its own shell: its parameters, and its follow task's
``follow_target_status``, whose orbit angle PX4 computes from FLW_TGT_DST. With FLW_TGT_DST 0,
as the bridge once sent, that angle is NaN and PX4 controls nothing (measured: the vehicle
drifted near where it entered the mode and never reached the point in five minutes); with the
bridge's 1 m it reached ALIGN 23 s after entering the mode. docs/guidance.md has the figures.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from bridge_run import BridgeRun
from px4_sitl import Px4Sitl
from test_px4_failsafes import await_state, px4_param, px4_topic

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(300)]


def test_follow_mode_on_px4_flies_to_the_point(px4: Px4Sitl, tmp_path: Path) -> None:
    run = BridgeRun(tmp_path, px4.vehicle_url, "--backend", "pymavlink", "--mode", "follow")
    try:
        await_state(run, "transit", 120)
        status = px4_topic(px4, "follow_target_status")
        held = [px4_param(px4, n) for n in ("FLW_TGT_DST", "FLW_TGT_FA", "FLW_TGT_RS")]
        await_state(run, "align", 150)  # within transit_capture_m of the point
    finally:
        run.stop()
    entered = [e for e in run.events("mission.state") if e.startswith("transit: ")]
    assert entered and "AUTO.FOLLOW_TARGET" in entered[0], entered
    assert held == [1.0, 180.0, pytest.approx(0.1)], held
    orbit = float(status["orbit_angle_setpoint"])
    assert math.isfinite(orbit), status  # NaN: PX4 would fly no target at all
