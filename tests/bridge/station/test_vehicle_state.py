"""Vehicle state from MAVLink messages: mode names (ArduPilot, PX4), armed, loss, units."""

from __future__ import annotations

import pytest
from mav_helpers import MAV, Sender
from pymavlink import mavutil

from bridge.modes import (
    ARDUCOPTER_MODES,
    PX4_AUTO_LOITER,
    PX4_AUTO_TAKEOFF,
    PX4_MAIN_AUTO,
    PX4_MAIN_OFFBOARD,
    PX4_MAIN_POSCTL,
    PX4_MODES,
    mode_name,
    mode_number,
    px4_custom_mode,
    px4_split,
)
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.vehicle_state import VehicleState


def parsed(data: bytes) -> list[object]:
    return MavlinkParser().feed(data)


def feed(state: VehicleState, data: bytes, now: float) -> None:
    for m in parsed(data):
        state.update(m, now)


@pytest.mark.parametrize(
    ("number", "name"),
    [(0, "STABILIZE"), (4, "GUIDED"), (5, "LOITER"), (6, "RTL"), (16, "POSHOLD")],
)
def test_ardupilot_heartbeat_mode_names(number: int, name: str) -> None:
    state = VehicleState()
    feed(state, Sender().heartbeat(custom_mode=number, armed=True), 1.0)
    snap = state.snapshot(1.5)
    assert snap.mode == name and snap.armed
    assert snap.heartbeat is not None and snap.heartbeat.mav_type == MAV.MAV_TYPE_HELICOPTER
    assert not snap.heartbeat_lost and snap.heartbeat_age_s == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("main", "sub", "name"),
    [
        (PX4_MAIN_POSCTL, 0, "POSCTL"),
        (PX4_MAIN_OFFBOARD, 0, "OFFBOARD"),
        (PX4_MAIN_AUTO, PX4_AUTO_TAKEOFF, "TAKEOFF"),
        (PX4_MAIN_AUTO, PX4_AUTO_LOITER, "LOITER"),
    ],
)
def test_px4_heartbeat_mode_names(main: int, sub: int, name: str) -> None:
    state = VehicleState()
    word = px4_custom_mode(main, sub)
    assert word == (main << 16) | (sub << 24) and px4_split(word) == (main, sub)
    feed(state, Sender().heartbeat(custom_mode=word, autopilot=MAV.MAV_AUTOPILOT_PX4), 2.0)
    snap = state.snapshot(2.0)
    assert snap.mode == name and not snap.armed
    assert snap.heartbeat is not None and snap.heartbeat.is_px4


def test_tables_agree_with_pymavlink() -> None:
    assert mavutil.mode_mapping_acm == ARDUCOPTER_MODES
    for (main, sub), name in PX4_MODES.items():
        theirs = mavutil.interpret_px4_mode(0, px4_custom_mode(main, sub))
        if theirs != "UNKNOWN":
            assert theirs == name
    for name in ("GUIDED", "LOITER", "RTL"):
        number = mode_number(MAV.MAV_AUTOPILOT_ARDUPILOTMEGA, name)
        assert mode_name(MAV.MAV_AUTOPILOT_ARDUPILOTMEGA, 1, number) == name
    for name in ("OFFBOARD", "TAKEOFF", "posctl"):
        assert mode_name(MAV.MAV_AUTOPILOT_PX4, 1, mode_number(12, name)) == name.upper()
    with pytest.raises(KeyError, match="BANANA"):
        mode_number(3, "BANANA")
    assert mode_name(3, 1, 99) == "Mode(99)"
    assert mode_name(12, 1, px4_custom_mode(4, 77)) == "Mode(4.77)"


def test_heartbeat_loss_after_the_timeout() -> None:
    state = VehicleState(heartbeat_timeout_s=3.0)
    assert state.snapshot(0.0).heartbeat_lost  # nothing heard yet
    feed(state, Sender().heartbeat(), 10.0)
    assert not state.snapshot(12.9).heartbeat_lost
    assert state.snapshot(13.1).heartbeat_lost
    feed(state, Sender().heartbeat(), 13.2)
    assert not state.snapshot(13.2).heartbeat_lost


def test_gcs_and_other_systems_are_ignored() -> None:
    state = VehicleState()
    gcs = Sender(255, 190)
    feed(state, gcs.heartbeat(mav_type=MAV.MAV_TYPE_GCS, autopilot=MAV.MAV_AUTOPILOT_INVALID), 1)
    assert state.heartbeat is None
    feed(state, Sender(7, 1).heartbeat(custom_mode=4), 2)
    feed(state, Sender(8, 1).heartbeat(custom_mode=6), 3)
    feed(state, Sender(8, 1).position(1.0, 2.0, 3.0), 3)
    assert state.heartbeat is not None and state.heartbeat.system == 7
    assert state.snapshot(3).mode == "GUIDED" and state.position is None


def test_position_attitude_gps_battery_estimator_texts() -> None:
    heli = Sender(1, 1)
    mav = heli.mav
    data = heli.heartbeat(custom_mode=4) + heli.position(32.0355716, 118.8145683, 12.5)
    data += heli.pack(mav.attitude_encode(0, 0.1, -0.2, 1.5, 0.01, 0.02, 0.03))
    data += heli.pack(mav.gps_raw_int_encode(0, 6, 320355716, 1188145683, 42500, 70, 120, 0, 0, 17))
    data += heli.pack(mav.sys_status_encode(0, 0, 0, 250, 22200, 1530, 87, 0, 0, 0, 0, 0, 0))
    data += heli.pack(mav.ekf_status_report_encode(0x1F, 0.1, 0.1, 0.1, 0.1, 0.1))
    data += heli.pack(mav.statustext_encode(6, b"PreArm: Motor Interlock Enabled"))
    state = VehicleState()
    feed(state, data, 5.0)
    snap = state.snapshot(5.0)
    pos, att, gps, bat, est = snap.position, snap.attitude, snap.gps, snap.battery, snap.estimator
    assert pos is not None and att is not None and gps is not None
    assert bat is not None and est is not None
    assert pos.lat_deg == pytest.approx(32.0355716) and pos.lon_deg == pytest.approx(118.8145683)
    assert pos.alt_rel_m == pytest.approx(12.5) and pos.v_north_m_s == pytest.approx(1.5)
    assert pos.v_east_m_s == pytest.approx(-0.2) and pos.heading_deg == pytest.approx(90.0)
    assert att.roll_deg == pytest.approx(5.7296, abs=1e-3) and att.yaw_deg == pytest.approx(
        85.944, abs=1e-3
    )
    assert gps.fix_type == 6 and gps.satellites == 17 and gps.hdop == pytest.approx(0.7)
    assert gps.alt_m == pytest.approx(42.5)
    assert bat.voltage_v == pytest.approx(22.2) and bat.current_a == pytest.approx(15.3)
    assert bat.remaining_pct == 87
    assert est.position_ok
    assert [t.text for t in snap.status_texts] == ["PreArm: Motor Interlock Enabled"]


def test_unknown_battery_values_are_none() -> None:
    heli = Sender()
    data = heli.heartbeat() + heli.pack(
        heli.mav.sys_status_encode(0, 0, 0, 0, 0xFFFF, -1, -1, 0, 0, 0, 0, 0, 0)
    )
    state = VehicleState()
    feed(state, data, 1.0)
    assert state.battery is not None
    assert (state.battery.voltage_v, state.battery.current_a, state.battery.remaining_pct) == (
        None,
        None,
        None,
    )
