"""Backend events become the same mission events the pymavlink path gives."""

from __future__ import annotations

from bridge.backends import (
    ArmedEvent,
    CommandDone,
    CommandFailed,
    HealthEvent,
    HomeEvent,
    ModeEvent,
    OffboardLost,
    PositionEvent,
    TextEvent,
)
from bridge.backends.mission_events import MAVSDK_MODES, MissionEvents
from bridge.mission.events import (
    CommandAck,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehiclePosition,
    VehicleText,
)
from bridge.modes import flavor_mode_name as mode_name
from sim_vehicle.heli import modes


def test_conversions() -> None:
    m = MissionEvents()
    assert m.convert(PositionEvent(1.0, 32.0, 118.0, 20.0, 10.0, 1.0, 2.0, -0.5)) == [
        VehiclePosition(32.0, 118.0, 20.0, 1.0, 2.0, -0.5)
    ]
    assert m.convert(ArmedEvent(1.0, True)) == [VehicleHeartbeat(True, "UNKNOWN")]
    assert m.convert(ModeEvent(1.1, "HOLD")) == [VehicleHeartbeat(True, "AUTO.LOITER")]
    assert m.convert(ModeEvent(1.2, "OFFBOARD")) == [VehicleHeartbeat(True, "OFFBOARD")]
    assert m.convert(HealthEvent(1.0, True, True, True)) == [VehicleGps(3), VehicleEkf(True)]
    assert m.convert(HealthEvent(1.0, False, True, False)) == [VehicleGps(0), VehicleEkf(False)]
    assert m.convert(CommandDone(1.0, "Disarm")) == [CommandAck("arm", True)]
    assert m.convert(CommandFailed(1.0, "Takeoff", "denied")) == [
        CommandAck("takeoff", False, "denied")
    ]
    assert m.convert(CommandDone(1.0, "SendSetPoint")) == []
    assert m.convert(TextEvent(1.0, "Gripper: grabbed bucket 2")) == [
        VehicleText("Gripper: grabbed bucket 2", 6)
    ]
    (lost,) = m.convert(OffboardLost(1.0, "set-points stopped for 0.5 s"))
    assert isinstance(lost, VehicleText) and "Offboard lost" in lost.text
    assert m.convert(HomeEvent(1.0, 32.0, 118.0, 10.0)) == []


def test_mode_names_match_the_pymavlink_path() -> None:
    """Each MAVSDK name is what the mission (bridge.mission.vehicle_events) calls the same PX4
    custom_mode."""
    by_mavsdk = {"HOLD": "AUTO.LOITER", "RETURN_TO_LAUNCH": "AUTO.RTL", "LAND": "AUTO.LAND",
                 "TAKEOFF": "AUTO.TAKEOFF", "FOLLOW_ME": "AUTO.FOLLOW_TARGET"}  # fmt: skip
    for mavsdk_name, px4_name in by_mavsdk.items():
        main, sub = modes.PX4_BY_NAME[px4_name]
        assert MAVSDK_MODES[mavsdk_name] == mode_name("px4", modes.px4_custom_mode(main, sub))
    offboard = modes.px4_custom_mode(modes.PX4_MAIN_OFFBOARD)
    assert mode_name("px4", offboard) == "OFFBOARD"
