"""The whole cargo mission through the MAVSDK backend against the simulator's px4 flavour.

MAVSDK keeps real time (its own threads), so the demo runs on the scaled clock at 4x: the
simulated platform and helicopter, the station and the pilot all on the loop's time, MAVSDK
between the pilot and the helicopter on its own loopback UDP port. The same mission as on the
pymavlink path: arm, take-off and OFFBOARD through MAVSDK's action and offboard plugins,
set-points through ``set_position_velocity_ned``, the gripper through its plugin, four buckets.
"""

from __future__ import annotations

from typing import Any

import pytest

from bridge import clock
from bridge.backends.mavsdk_backend import MavsdkBackend
from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun, run_demo
from gcs.demo.system import DemoOptions

SPEEDUP = 4.0
FAST = (("SIM_GPS_DELAY", 2.0), ("COM_SPOOLUP_TIME", 2.0))


@pytest.mark.slow  # a whole mission
@pytest.mark.timeout(600)
def test_mission_through_mavsdk_delivers_four_buckets() -> None:
    records: list[Record] = []
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext) -> None:
        ctx.system.pilot.add_listener(records.append)
        seen["pilot"] = ctx.system.pilot

    options = DemoOptions(flavor="px4", backend="mavsdk", heli_params=FAST)
    report = clock.run(
        run_demo(options, DemoRun(duration_s=900, script=script)), SPEEDUP, elastic=True
    )
    assert report["buckets_delivered"] == 4, report
    assert report["phase"] == "done" and report["ended"] == "finished"
    assert report["simulator_cargo"]["delivered_to"] == {1: 5, 2: 6, 3: 7, 4: 8}
    pilot = seen["pilot"]
    assert isinstance(pilot.backend, MavsdkBackend)
    assert pilot.sent["SendSetPoint"] > 1000 and pilot.sent["Arm"] >= 1
    assert pilot.sent["Gripper"] >= 8
    assert "HEARTBEAT" not in pilot.sent  # MAVSDK sends its own
    states = [r.name for r in records if r.kind == "state"]
    assert "offboard" in states and states[-1] == "done"
    entered = [r for r in records if r.name == "transit" and "mode OFFBOARD" in r.detail]
    assert entered
    assert not [r for r in records if r.name == "offboard lost"]
    err = report["tracking_error_m"]
    assert 0 < err["rms"] <= err["p95"] < 0.3
    print(f"\nMAVSDK mission: {report['mission_time_s']} s, tracking {err}")
