"""The pilot's supervisor and output guard in a running demo (virtual clock): a fault inside the
mission, or a set-point that must not leave, puts the simulated helicopter in its safe mode
with one alarm, while the ground station's heartbeat goes on."""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

import pytest
from demo_helpers import names, phase_is, run_virtual, wait_for

from bridge.guidance.setpoint import SetPoint
from bridge.mission import Record
from bridge.modes import MISSION_MODE_NUMBERS
from bridge.station.station import VehicleMessage
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions

pytestmark = pytest.mark.timeout(90)
SETPOINT = "SET_POSITION_TARGET_GLOBAL_INT"
ARDUPILOT_MODES = MISSION_MODE_NUMBERS["ardupilot"]  # the mission's modes as custom_mode
AFTER_S = 8.0  # loop time watched after the fault


class Kept(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@pytest.fixture
def pilot_log() -> Iterator[Kept]:
    """What the ``deckhand.pilot`` logger says at error level (whatever else is configured)."""
    handler = Kept()
    logger = logging.getLogger("deckhand.pilot")
    logger.addHandler(handler)
    yield handler
    logger.removeHandler(handler)


async def heli_modes(ctx: DemoContext, modes: list[int]) -> None:
    """The custom mode of every HEARTBEAT the simulated helicopter sends."""
    sub = ctx.system.station.subscribe("heli modes", kinds=[VehicleMessage])
    async for event in sub:
        assert isinstance(event, VehicleMessage)
        msg = event.msg
        if msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 1 and msg.autopilot != 8:
            modes.append(msg.custom_mode)


def fly_then(break_it: Any, seen: dict[str, Any], records: list[Record]) -> None:
    """Fly to the first alignment, ``break_it(pilot)``, and watch for ``AFTER_S`` more."""
    modes: list[int] = []

    async def script(ctx: DemoContext) -> None:
        watch = asyncio.create_task(heli_modes(ctx, modes))
        pilot = ctx.system.pilot
        await wait_for(ctx, phase_is(ctx, "align"))
        seen["mode_before"] = modes[-1]
        seen["heartbeats"] = pilot.sent.get("HEARTBEAT", 0)
        seen["setpoints"] = pilot.sent.get(SETPOINT, 0)
        seen["at"] = len(records)
        break_it(pilot)
        await asyncio.sleep(AFTER_S)
        seen["heartbeats"] = pilot.sent.get("HEARTBEAT", 0) - seen["heartbeats"]
        seen["setpoints"] = pilot.sent.get(SETPOINT, 0) - seen["setpoints"]
        seen["modes"] = modes[-3:]
        seen["faults"] = pilot.supervisor.faults
        seen["refused"] = pilot.setpoints_refused
        seen["done"] = True
        watch.cancel()

    run_virtual(DemoOptions(), DemoRun(script=script, until=lambda c: "done" in seen), records)


def test_a_fault_inside_guidance_mid_flight_holds_with_one_alarm(pilot_log: Kept) -> None:
    records: list[Record] = []
    seen: dict[str, Any] = {}

    def explode(*args: object, **kwargs: object) -> SetPoint:
        raise RuntimeError("guidance exploded\nsecond line")

    def break_guidance(pilot: Any) -> None:
        pilot.mission.guidance.setpoint = explode  # raises on every tick from now on

    fly_then(break_guidance, seen, records)
    after = records[seen["at"] :]
    faults = [r for r in after if r.name == "internal fault"]
    assert len(faults) == 1, names(after, "alarm")
    assert faults[0].kind == "alarm"
    where, text = faults[0].detail.split(": ", 1)
    assert where in ("mission", "mission tick")  # a TARGETS or the timer: whichever came first
    assert text == "RuntimeError: guidance exploded"  # one line
    assert seen["faults"] > 20  # the same fault at every tick: counted, alarmed once
    safe = [r for r in after if r.name == "safe state"]
    assert len(safe) == 1 and safe[0].detail == f"hold: internal fault in {where}"
    assert seen["mode_before"] == ARDUPILOT_MODES["guided"]
    assert seen["modes"] == [ARDUPILOT_MODES["hold"]] * 3  # BRAKE: the autopilot's own hold
    assert seen["heartbeats"] >= AFTER_S - 1  # the GCS heartbeat went on at 1 Hz
    assert seen["setpoints"] == 0
    (logged,) = [r for r in pilot_log.records if "internal fault" in r.getMessage()]
    assert logged.exc_info is not None and "guidance exploded" in str(logged.exc_info[1])


@pytest.mark.parametrize("bad", ["nan", "outside"])
def test_a_bad_setpoint_is_never_sent(bad: str) -> None:
    """The guard after the mission's clamp: a NaN, or a point 500 m off with the clamp gone."""
    records: list[Record] = []
    seen: dict[str, Any] = {}

    def break_setpoints(pilot: Any) -> None:
        mission, real = pilot.mission, pilot.mission.guidance.setpoint

        def wrong(*args: object, **kwargs: object) -> SetPoint:
            sp: SetPoint = real(*args, **kwargs)
            if bad == "nan":
                return replace(sp, lat_deg=math.nan)
            return sp.moved(sp.lat_deg + 500.0 / 111_320.0, sp.lon_deg)

        mission.guidance.setpoint = wrong
        mission._fence = lambda sp: sp  # the mission's own clamp gone: only the guard is left

    fly_then(break_setpoints, seen, records)
    after = records[seen["at"] :]
    refused = [r for r in after if r.name == "set-point refused"]
    assert len(refused) == 1 and refused[0].kind == "alarm"
    want = "lat_deg is not finite" if bad == "nan" else "outside the geofence: "
    assert refused[0].detail.startswith(want), refused[0].detail
    assert "internal fault" not in names(after)
    assert seen["refused"] >= 1 and seen["setpoints"] == 0
    assert seen["modes"] == [ARDUPILOT_MODES["hold"]] * 3
    assert seen["heartbeats"] >= AFTER_S - 1


def test_the_configured_fault_action_is_taken() -> None:
    """fault_action land: the helicopter is handed to the autopilot's LAND."""
    records: list[Record] = []
    seen: dict[str, Any] = {}

    def land_on_fault(pilot: Any) -> None:
        pilot.config = replace(pilot.config, fault_action="land")
        pilot.fault("a test", ValueError("math domain error"))

    fly_then(land_on_fault, seen, records)
    after = records[seen["at"] :]
    assert [r.detail for r in after if r.name == "internal fault"] == [
        "a test: ValueError: math domain error"
    ]
    assert seen["modes"][-1] == ARDUPILOT_MODES["land"]
