"""One vehicle: another MAVLink system on the helicopter's radio changes nothing (virtual clock).

The demo's simulated helicopter (system 1) flies on loopback UDP; an impostor, a real pymavlink
sender at system 2, transmits from the helicopter's own socket (``inject_vehicle_link``: a
second transmitter on the same radio, which no address check can tell apart). Its heartbeats
must not hide the real helicopter's silence, and its armed heartbeat, good fix, ready EKF,
"run-up complete" and acknowledgements must not walk the mission past preflight.
"""

from __future__ import annotations

import asyncio
from typing import Any

import pytest
from demo_helpers import names, phase_is, run_virtual, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission import Record
from bridge.mission.vehicle_events import ACKED, EKF_READY
from bridge.pilot.mavlink_side import pack_next
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions

pytestmark = pytest.mark.timeout(120)
M = mavlink
FOREIGN_2 = "vehicle: another system 2 on the vehicle link"


class Impostor:
    """A fake helicopter at system 2 that says everything the mission waits for."""

    def __init__(self, system: int = 2) -> None:
        self.mav = M.MAVLink(None, system, M.MAV_COMP_ID_AUTOPILOT1)

    def heartbeat(self) -> bytes:
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_SAFETY_ARMED
        hb = self.mav.heartbeat_encode(M.MAV_TYPE_HELICOPTER, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                       base, 4, M.MAV_STATE_ACTIVE)  # fmt: skip  # GUIDED
        return pack_next(hb, self.mav)

    def everything(self, lat_deg: float, lon_deg: float, alt_m: float) -> bytes:
        m = self.mav
        lat, lon, alt = round(lat_deg * 1e7), round(lon_deg * 1e7), round(alt_m * 1000)
        msgs: list[Any] = [
            m.global_position_int_encode(0, lat, lon, alt, 0, 0, 0, 0, 0),
            m.gps_raw_int_encode(0, 6, lat, lon, alt, 50, 80, 0, 0, 20),
            m.ekf_status_report_encode(EKF_READY, 0.1, 0.1, 0.1, 0.1, 0.1),
            m.statustext_encode(M.MAV_SEVERITY_INFO, b"run-up complete"),
            *(m.command_ack_encode(cmd, M.MAV_RESULT_ACCEPTED, 0, 0, 255, 190) for cmd in ACKED),
        ]
        return self.heartbeat() + b"".join(pack_next(msg, m) for msg in msgs)


def foreign_alarms(records: list[Record]) -> list[str]:
    return [r.detail for r in records if r.kind == "alarm" and r.name == "foreign traffic"]


def test_another_systems_heartbeats_do_not_mask_the_vehicles_loss() -> None:
    records: list[Record] = []
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext) -> None:
        system, impostor = ctx.system, Impostor()

        async def beat() -> None:
            while True:
                system.inject_vehicle_link(impostor.heartbeat())
                await asyncio.sleep(1.0)

        # It starts once the real helicopter is pinned (first come: see the next test).
        await wait_for(ctx, lambda: system.station.vehicle().pinned == (1, 1), 60.0)
        task = asyncio.get_running_loop().create_task(beat())
        try:
            await wait_for(ctx, phase_is(ctx, "transit", "align"), 200.0)
            seen["muted_at"] = len(records)
            system.mute_vehicle()  # the real helicopter falls silent; system 2 goes on
            await wait_for(ctx, lambda: "vehicle heartbeat lost" in names(records), 15.0)
        finally:
            task.cancel()
            seen["done"] = True  # end the run (also when a wait failed)

    run_virtual(DemoOptions(), DemoRun(script=script, until=lambda c: "done" in seen), records)
    after = records[seen["muted_at"] :]
    assert "vehicle heartbeat lost" in names(after, "alarm")
    assert foreign_alarms(records) == [FOREIGN_2]  # one alarm, however many heartbeats


def test_impostor_cannot_walk_the_mission_past_preflight() -> None:
    """The real helicopter never gets a GPS fix (so never arms); system 2 claims it all, from
    before the helicopter is first heard: ``vehicle_sysid=1`` (``--vehicle-sysid 1``) pins the
    helicopter, where the first autopilot heard would have been the impostor."""
    records: list[Record] = []
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext) -> None:
        system, impostor = ctx.system, Impostor()
        lat, lon, alt = system.vehicle.home
        for _ in range(int(30 / 0.04)):  # 30 s of everything at 25 Hz, faster than the real
            system.inject_vehicle_link(impostor.everything(lat, lon, alt))  # one's streams
            await asyncio.sleep(0.04)
        stats = system.station.link_stats("vehicle")
        seen.update(phase=system.pilot.mission.phase.value, foreign=stats.foreign,
                    armed=system.vehicle.flight.armed)  # fmt: skip

    options = DemoOptions(heli_params=(("SIM_GPS_DELAY", 1e6),), vehicle_sysid=1)
    run_virtual(options, DemoRun(script=script, until=lambda c: "phase" in seen), records)
    assert seen["phase"] == "preflight" and not seen["armed"]
    states = names(records, "state")
    assert "set_guided" not in states and "arming" not in states, states
    assert seen["foreign"] >= 750 * 13  # every message of system 2 counted
    assert foreign_alarms(records) == [FOREIGN_2]
