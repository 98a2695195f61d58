"""Set-points and commands as MAVLink: frames, type_masks, parameters, and back."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.guidance import SetPoint
from bridge.mission import (
    Arm,
    Disarm,
    Gripper,
    Land,
    MotorInterlock,
    Record,
    RequestStreams,
    ReturnHome,
    SetMode,
    Takeoff,
)
from bridge.mission.events import CommandAck, VehicleEkf, VehicleHeartbeat, VehiclePosition
from bridge.mission.vehicle_events import events_from_mavlink
from bridge.modes import flavor_mode_name as mode_name
from bridge.pilot.mavlink_side import (
    FRAME,
    TYPE_MASK,
    CommandEncoder,
    encode_setpoint,
    setpoint_fields,
    yaw_rad,
)

SP = SetPoint(1.5, 32.0356123, 118.8146456, 17.25, 1.5, -0.5, 0.25, 200.0)


def _mav() -> mavlink.MAVLink:
    return mavlink.MAVLink(None, srcSystem=255, srcComponent=190)


def _roundtrip(msg: mavlink.MAVLink_message) -> mavlink.MAVLink_message:
    mav = _mav()
    parsed = mavlink.MAVLink(None).parse_buffer(msg.pack(mav))
    assert parsed is not None and len(parsed) == 1
    return parsed[0]


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_type_mask_uses_position_velocity_and_yaw(flavor: str) -> None:
    mask = TYPE_MASK[flavor]
    ignored = (
        mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    )
    used = (
        mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_FORCE_SET
    )
    assert mask == ignored == 2496
    assert mask & used == 0
    # ArduPilot's documented "Use Pos+Vel" (0x0DC0) with the yaw bit cleared
    assert mask == 0x0DC0 & ~mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE


def test_frames_per_autopilot() -> None:
    assert FRAME["ardupilot"] == mavlink.MAV_FRAME_GLOBAL_INT == 5
    # PX4's docs say MAV_FRAME_GLOBAL, its receiver accepts only the *_INT global frames
    assert FRAME["px4"] == mavlink.MAV_FRAME_GLOBAL_INT


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_setpoint_round_trip(flavor: str) -> None:
    msg = _roundtrip(encode_setpoint(_mav(), SP, flavor, 1, 1, 1500))
    assert msg.get_type() == "SET_POSITION_TARGET_GLOBAL_INT"
    assert msg.coordinate_frame == FRAME[flavor] and msg.type_mask == TYPE_MASK[flavor]
    assert (msg.lat_int, msg.lon_int) == (320356123, 1188146456)
    assert msg.alt == pytest.approx(17.25)
    assert (msg.vx, msg.vy, msg.vz) == pytest.approx((1.5, -0.5, 0.25))
    assert msg.yaw == pytest.approx(math.radians(200.0 - 360.0), abs=1e-6)
    assert msg.time_boot_ms == 1500 and msg.target_system == 1


def test_setpoint_refuses_bad_values() -> None:
    with pytest.raises(ValueError, match="lat_deg"):
        setpoint_fields(SetPoint(0.0, math.nan, 0.0, 0.0), "px4")
    with pytest.raises(ValueError, match="flavour"):
        setpoint_fields(SP, "inav")


def test_yaw_wraps() -> None:
    assert yaw_rad(180.0) == pytest.approx(-math.pi)
    assert yaw_rad(-90.0) == pytest.approx(-math.pi / 2)


def _cmd(flavor: str, cmd: object) -> mavlink.MAVLink_message:
    msgs = CommandEncoder(_mav(), flavor).encode(cmd, 2.0)  # type: ignore[arg-type]
    assert len(msgs) == 1
    return _roundtrip(msgs[0])


def test_interlock_arm_takeoff_gripper() -> None:
    m = _cmd("ardupilot", MotorInterlock(True))
    assert (m.command, m.param1, m.param2) == (mavlink.MAV_CMD_DO_AUX_FUNCTION, 32, 2)
    assert _cmd("ardupilot", MotorInterlock(False)).param2 == 0
    assert _cmd("px4", Arm()).param1 == 1 and _cmd("px4", Disarm()).param1 == 0
    assert _cmd("ardupilot", Takeoff(6.0, 16.0)).param7 == 6.0
    assert _cmd("px4", Takeoff(6.0, 16.0)).param7 == 16.0
    g = _cmd("px4", Gripper(True))
    assert (g.command, g.param2) == (mavlink.MAV_CMD_DO_GRIPPER, mavlink.GRIPPER_ACTION_GRAB)
    assert _cmd("px4", Gripper(False)).param2 == mavlink.GRIPPER_ACTION_RELEASE
    assert _cmd("px4", Land()).command == mavlink.MAV_CMD_NAV_LAND
    assert _cmd("px4", ReturnHome()).command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH


def test_modes() -> None:
    a = _cmd("ardupilot", SetMode("guided"))
    assert (a.command, a.param1, a.param2) == (mavlink.MAV_CMD_DO_SET_MODE, 1, 4)
    p = _cmd("px4", SetMode("guided"))
    assert (p.param2, p.param3) == (6, 0)
    assert (_cmd("px4", SetMode("land")).param2, _cmd("px4", SetMode("land")).param3) == (4, 6)
    assert _cmd("ardupilot", SetMode("return")).param2 == 6


def test_streams_and_records() -> None:
    enc = CommandEncoder(_mav(), "ardupilot")
    msgs = [_roundtrip(m) for m in enc.encode(RequestStreams((("GLOBAL_POSITION_INT", 20.0),)), 0)]
    assert msgs[0].command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL
    assert (msgs[0].param1, msgs[0].param2) == (33, 50_000)
    assert enc.encode(Record(0.0, "info", "x"), 0.0) == []
    with pytest.raises(ValueError, match="NOPE"):
        enc.encode(RequestStreams((("NOPE", 1.0),)), 0.0)


def test_events_from_mavlink() -> None:
    mav = _mav()
    hb = mav.heartbeat_encode(
        mavlink.MAV_TYPE_HELICOPTER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mavlink.MAV_MODE_FLAG_SAFETY_ARMED | 1, 4, mavlink.MAV_STATE_ACTIVE,
    )  # fmt: skip
    assert events_from_mavlink(_roundtrip(hb), "ardupilot") == [VehicleHeartbeat(True, "GUIDED")]
    gcs = mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert events_from_mavlink(_roundtrip(gcs), "ardupilot") == []
    pos = mav.global_position_int_encode(0, 320356000, 1188146000, 17500, 7500, 150, -20, 5, 0)
    assert events_from_mavlink(_roundtrip(pos), "px4") == [
        VehiclePosition(32.0356, 118.8146, 17.5, 1.5, -0.2, 0.05)
    ]
    ack = mav.command_ack_encode(mavlink.MAV_CMD_DO_AUX_FUNCTION, mavlink.MAV_RESULT_ACCEPTED)
    assert events_from_mavlink(_roundtrip(ack), "ardupilot") == [CommandAck("interlock", True)]
    ekf = mav.ekf_status_report_encode(0x33, 0, 0, 0, 0, 0)
    assert events_from_mavlink(_roundtrip(ekf), "ardupilot") == [VehicleEkf(True)]
    ekf = mav.ekf_status_report_encode(0x33 | mavlink.EKF_CONST_POS_MODE, 0, 0, 0, 0, 0)
    assert events_from_mavlink(_roundtrip(ekf), "ardupilot") == [VehicleEkf(False)]


def test_px4_mode_names() -> None:
    assert mode_name("px4", 6 << 16) == "OFFBOARD"
    assert mode_name("px4", (4 << 16) | (6 << 24)) == "AUTO.LAND"
    assert mode_name("ardupilot", 9) == "LAND"


def test_gcs_heartbeat() -> None:
    hb = _roundtrip(CommandEncoder(_mav(), "px4").heartbeat())
    assert hb.get_type() == "HEARTBEAT" and hb.type == mavlink.MAV_TYPE_GCS
    assert events_from_mavlink(hb, "px4") == []
