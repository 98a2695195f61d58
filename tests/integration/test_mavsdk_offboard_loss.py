"""Loss of offboard through the MAVSDK backend, in the running mission, and the way back.

The demo flies the px4 flavour through MAVSDK on the scaled clock; once on the first leg,
another ground station (a COMMAND_LONG from system 254 fed to the simulated helicopter) puts
the helicopter in AUTO.LOITER. The backend reports the loss, the pilot raises the alarm
``offboard lost`` and pauses the mission (hold); the operator's resume re-enters OFFBOARD and
the legs go on.
"""

from __future__ import annotations

import asyncio
from typing import Any

import pytest
from demo_helpers import phase_is, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge import clock
from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun, run_demo
from gcs.demo.system import DemoOptions

SPEEDUP = 4.0
FAST = (("SIM_GPS_DELAY", 2.0), ("COM_SPOOLUP_TIME", 2.0))


@pytest.mark.timeout(150)
def test_offboard_loss_pauses_and_resume_reenters_offboard() -> None:
    records: list[Record] = []
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext) -> None:
        pilot, vehicle = ctx.system.pilot, ctx.system.vehicle
        pilot.add_listener(records.append)
        await wait_for(ctx, phase_is(ctx, "align", "descend"), 200)
        other = mavlink.MAVLink(None, 254, 190)
        hold = other.command_long_encode(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 4, 3, 0, 0, 0, 0)
        vehicle.feed(hold.pack(other), asyncio.get_running_loop().time())
        await wait_for(ctx, lambda: any(r.name == "offboard lost" for r in records), 20)
        await wait_for(ctx, phase_is(ctx, "hold"), 10)
        seen["mode_in_hold"] = pilot.mission.world.mode
        pilot.resume()
        await wait_for(ctx, lambda: pilot.mission.world.mode == "OFFBOARD", 20)
        await wait_for(ctx, lambda: not phase_is(ctx, "hold")(), 10)
        seen["resumed_in"] = pilot.mission.phase.value
        await wait_for(ctx, lambda: any(r.name == "grab" for r in records), 200)
        seen["done"] = True

    options = DemoOptions(flavor="px4", backend="mavsdk", heli_params=FAST)
    run = DemoRun(duration_s=400, script=script, until=lambda ctx: "done" in seen)
    report = clock.run(run_demo(options, run), SPEEDUP, elastic=True)
    assert seen.get("done"), (report, [(r.name, r.detail) for r in records if r.kind != "info"])
    (lost,) = [r for r in records if r.name == "offboard lost" and r.kind == "alarm"]
    assert lost.kind == "alarm" and "flight mode changed to HOLD" in lost.detail
    cleared = [r for r in records if r.name == "offboard lost" and r.kind == "cleared"]
    assert [r.detail for r in cleared] == ["resumed"]  # the alarm ends with the resume
    assert seen["mode_in_hold"] == "AUTO.LOITER"
    assert seen["resumed_in"] in ("transit", "align", "descend", "grab", "climb")
