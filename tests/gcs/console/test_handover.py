"""``gcs.handover.Flight`` over the demo on the virtual clock: airborne and survey refusals by
phase, and each safe state handed to the simulated helicopter's autopilot in either flavour,
confirmed by the mode it reports."""

from __future__ import annotations

import asyncio
from typing import Any

import pytest
from demo_helpers import run_virtual, wait_for

from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from gcs.handover import Flight

pytestmark = pytest.mark.timeout(120)


def fly_and_hand_over(options: DemoOptions, action: str) -> dict[str, Any]:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext) -> None:
        flight = Flight(ctx.system.station, ctx.system.pilot)
        mission = ctx.system.pilot.mission
        seen["idle"] = (flight.airborne(), flight.survey_refusal())
        await wait_for(ctx, lambda: mission.phase.value == "transit")
        seen["transit"] = flight.airborne()
        seen["line"] = await flight.hand_over(action)  # type: ignore[arg-type]
        seen["sim_mode"] = ctx.system.vehicle.mode_name
        seen["done"] = True

    run_virtual(options, DemoRun(script=script, until=lambda c: "done" in seen))
    return seen


@pytest.mark.parametrize(
    ("flavor", "action", "mode"),
    [("ardupilot", "return", "RTL"), ("px4", "land", "AUTO.LAND"), ("px4", "hold", "AUTO.LOITER")],
)
def test_hand_over_waits_for_the_helicopter_to_report_the_safe_mode(
    flavor: str, action: str, mode: str
) -> None:
    seen = fly_and_hand_over(DemoOptions(flavor=flavor), action)
    assert seen["idle"] == (None, None)
    assert seen["transit"] == "the helicopter is airborne (transit)"
    assert seen["line"] == f"{action}: the helicopter reports {mode}"
    assert seen["sim_mode"] == mode


def test_an_answer_to_another_ground_station_is_no_answer_to_the_hand_over() -> None:
    """MAVProxy (255, 230) shares the radio: the helicopter's ACK of MAVProxy's DO_SET_MODE
    must not count as the answer to ours while the helicopter does not answer us."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from bridge.pilot.mavlink_side import pack_next

    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext) -> None:
        system = ctx.system
        flight = Flight(system.station, system.pilot)
        await wait_for(ctx, lambda: system.pilot.mission.phase.value == "transit")
        system.mute_vehicle()  # the helicopter still hears, but we no longer hear it
        task = asyncio.get_running_loop().create_task(flight.hand_over("hold", timeout_s=2.0))
        await asyncio.sleep(0.5)
        heli = mavlink.MAVLink(None, 1, 1)  # the helicopter's own identity, on its own radio
        ack = heli.command_ack_encode(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_ACCEPTED,
                                      0, 0, 255, 230)  # fmt: skip
        system.inject_vehicle_link(pack_next(ack, heli))
        seen["line"] = await task
        seen["done"] = True

    run_virtual(DemoOptions(), DemoRun(script=script, until=lambda c: "done" in seen))
    assert seen["line"].startswith("hold: sent, no answer from the helicopter within 2 s")
