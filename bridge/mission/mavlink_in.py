"""pymavlink messages to mission events: the mission never sees a wire format.

``events_from_mavlink(msg, flavor)`` maps HEARTBEAT, GLOBAL_POSITION_INT, GPS_RAW_INT,
EKF_STATUS_REPORT, COMMAND_ACK and STATUSTEXT; anything else gives no event. Only the
autopilot's messages count (a ground station's or gimbal's HEARTBEAT says nothing of the
helicopter); which system is the vehicle, and whether the values are sane, the station has
checked before (``VehicleMessage.trusted``). Given ``to`` (our system and component), a
COMMAND_ACK addressed to another ground station (target not 0 and not ours) gives no event:
it answers someone else's command.
"""

from __future__ import annotations

from typing import Any, Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission.events import (
    AckedCommand,
    CommandAck,
    Event,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehiclePosition,
    VehicleText,
)

#: ArduCopter custom mode numbers to names.
ARDUCOPTER_MODE_NAMES: Final[dict[int, str]] = {
    0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL",
    7: "CIRCLE", 9: "LAND", 16: "POSHOLD", 17: "BRAKE", 20: "GUIDED_NOGPS", 21: "SMART_RTL",
    23: "FOLLOW",
}  # fmt: skip
PX4_MAIN: Final[dict[int, str]] = {
    1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD", 7: "STABILIZED",
}  # fmt: skip
PX4_AUTO: Final[dict[int, str]] = {
    1: "READY", 2: "TAKEOFF", 3: "LOITER", 4: "MISSION", 5: "RTL", 6: "LAND", 8: "FOLLOW_TARGET",
    9: "PRECLAND",
}  # fmt: skip
ACKED: Final[dict[int, AckedCommand]] = {
    mavlink.MAV_CMD_DO_SET_MODE: "mode",
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM: "arm",
    mavlink.MAV_CMD_DO_AUX_FUNCTION: "interlock",
    mavlink.MAV_CMD_NAV_TAKEOFF: "takeoff",
    mavlink.MAV_CMD_DO_GRIPPER: "gripper",
    mavlink.MAV_CMD_NAV_LAND: "land",
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: "return",
    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: "streams",
}
#: What ArduPilot's pre-arm check wants of the EKF: attitude, horizontal velocity, absolute
#: horizontal and vertical position.
EKF_READY: Final = (
    mavlink.EKF_ATTITUDE
    | mavlink.EKF_VELOCITY_HORIZ
    | mavlink.EKF_POS_HORIZ_ABS
    | mavlink.EKF_POS_VERT_ABS
)
EKF_BAD: Final = mavlink.EKF_CONST_POS_MODE | mavlink.EKF_UNINITIALIZED
_ACCEPTED: Final = (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_IN_PROGRESS)
_NOT_VEHICLES: Final = (
    mavlink.MAV_TYPE_GCS,
    mavlink.MAV_TYPE_GIMBAL,
    mavlink.MAV_TYPE_ADSB,
    mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
)


def mode_name(flavor: str, custom_mode: int) -> str:
    """A HEARTBEAT custom_mode as a name (GUIDED, OFFBOARD, AUTO.LAND, ...)."""
    if flavor == "ardupilot":
        return ARDUCOPTER_MODE_NAMES.get(custom_mode, f"MODE{custom_mode}")
    main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
    name = PX4_MAIN.get(main, f"MODE{main}")
    return f"AUTO.{PX4_AUTO.get(sub, sub)}" if name == "AUTO" else name


def addressed_to(msg: Any, to: tuple[int, int] | None) -> bool:
    """Whether an addressed message (``target_system``, ``target_component``) is for ``to``
    (0 is everyone); True without ``to``."""
    if to is None:
        return True
    system, component = to
    return msg.target_system in (0, system) and msg.target_component in (0, component)


def events_from_mavlink(msg: Any, flavor: str, to: tuple[int, int] | None = None) -> list[Event]:
    """The mission events a pymavlink message carries (an empty list for the rest)."""
    kind = msg.get_type()
    if kind == "HEARTBEAT":
        if msg.type in _NOT_VEHICLES or msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
            return []
        armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        return [VehicleHeartbeat(armed, mode_name(flavor, msg.custom_mode))]
    if kind == "GLOBAL_POSITION_INT":
        return [
            VehiclePosition(
                msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0,
                msg.vx / 100.0, msg.vy / 100.0, msg.vz / 100.0,
            )
        ]  # fmt: skip
    if kind == "GPS_RAW_INT":
        return [VehicleGps(msg.fix_type, msg.satellites_visible)]
    if kind == "EKF_STATUS_REPORT":
        ok = (msg.flags & EKF_READY) == EKF_READY and not msg.flags & EKF_BAD
        return [VehicleEkf(ok)]
    if kind == "COMMAND_ACK":
        acked = ACKED.get(msg.command)
        if acked is None or not addressed_to(msg, to):
            return []
        accepted = msg.result in _ACCEPTED
        return [CommandAck(acked, accepted, "" if accepted else f"MAV_RESULT {msg.result}")]
    if kind == "STATUSTEXT":
        return [VehicleText(str(msg.text), msg.severity)]
    return []
