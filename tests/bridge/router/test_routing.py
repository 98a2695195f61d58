"""mavlink-router's rules, sans-IO: broadcast, addressed, no loop, deckhand's own system."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.modes import px4_custom_mode
from bridge.router.routing import NO_TARGET, Routes, target_of
from bridge.router.safety import moves_vehicle, requested_mode

MAV = mavlink.MAVLink(None, 255, 0)


def routes() -> Routes:
    r = Routes("vehicle", own=(255, 190))
    r.heard("vehicle", (1, 1))
    r.heard("qgc", (255, 190))
    r.heard("mp", (254, 1))
    r.heard("mp", (254, 2))
    return r


def test_targets_of_messages_with_and_without_fields() -> None:
    assert target_of(MAV.heartbeat_encode(6, 8, 0, 0, 0)) == (NO_TARGET, NO_TARGET)
    assert target_of(MAV.param_request_list_encode(1, 0)) == (1, 0)


def test_broadcast_goes_everywhere_but_back() -> None:
    r = routes()
    assert r.accepts("qgc", (1, 1), (0, 0)) and r.accepts("mp", (1, 1), (NO_TARGET, NO_TARGET))
    assert not r.accepts("vehicle", (1, 1), (0, 0))  # heard from there: a loop


def test_addressed_goes_where_the_target_was_heard() -> None:
    r = routes()
    assert r.accepts("mp", (1, 1), (254, 2)) and not r.accepts("qgc", (1, 1), (254, 2))
    assert r.accepts("mp", (1, 1), (254, 0))  # component 0: any of the system's
    assert not r.accepts("mp", (1, 1), (254, 3))  # a component never heard there
    assert r.accepts("vehicle", (254, 1), (1, 1)) and not r.accepts("vehicle", (254, 1), (2, 1))


def test_addressed_to_deckhand_stays_off_the_vehicle_link() -> None:
    r = routes()
    r.heard("vehicle", (255, 190))  # even if another ground station on the radio has that id
    assert not r.accepts("vehicle", (254, 1), (255, 190))
    assert r.accepts("qgc", (254, 1), (255, 190))  # the endpoint that has the pair still does


def test_what_moves_the_helicopter() -> None:
    assert moves_vehicle(MAV.set_mode_encode(1, 1, 6)) == "SET_MODE"
    rtl = MAV.command_long_encode(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 6, 0, 0, 0, 0, 0)
    assert moves_vehicle(rtl) == "COMMAND_LONG DO_SET_MODE"
    assert requested_mode(rtl, "ardupilot") == "RTL"
    arm = MAV.command_long_encode(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0
    )
    assert moves_vehicle(arm) == "COMMAND_LONG COMPONENT_ARM_DISARM"
    assert requested_mode(arm, "ardupilot") is None
    item = MAV.mission_item_int_encode(1, 1, 0, 6, 16, 0, 1, 0, 0, 0, 0, 0, 0, 0)
    assert moves_vehicle(item) == "MISSION_ITEM_INT"
    assert moves_vehicle(MAV.param_request_list_encode(1, 0)) is None
    assert moves_vehicle(MAV.heartbeat_encode(6, 8, 0, 0, 0)) is None
    px4 = MAV.command_long_encode(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 4, 5, 0, 0, 0, 0)
    assert requested_mode(px4, "px4") == "AUTO.RTL"
    assert requested_mode(MAV.set_mode_encode(1, 1, px4_custom_mode(6)), "px4") == "OFFBOARD"
    land = MAV.command_long_encode(1, 1, mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)
    assert requested_mode(land, "ardupilot") == "LAND"
