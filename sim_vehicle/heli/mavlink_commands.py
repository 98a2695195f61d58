"""COMMAND_LONG / COMMAND_INT (and SET_MODE), each answered with a COMMAND_ACK.

A refusal carries its reason twice: a STATUSTEXT with the text and COMMAND_ACK's result
(DENIED, FAILED, TEMPORARILY_REJECTED or UNSUPPORTED), with ``result_param2`` a small code of
the reason (1 not ready, 2 interlock, 3 mode, 4 not armed, 5 not landed, 6 bad value).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geodesy import flat_earth_offset
from sim_vehicle.heli import modes
from sim_vehicle.heli.setpoints import Setpoint

if TYPE_CHECKING:
    from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink
ACCEPTED, DENIED, FAILED = M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED
UNSUPPORTED, TEMP = M.MAV_RESULT_UNSUPPORTED, M.MAV_RESULT_TEMPORARILY_REJECTED
NOT_READY, INTERLOCK, BAD_MODE, NOT_ARMED, NOT_LANDED, BAD_VALUE = 1, 2, 3, 4, 5, 6
AUX_MOTOR_INTERLOCK = 32
PX4_ARMING_DENIED = "Arming denied: Resolve system health failures first"
FORCE_MAGIC = 21196

Result = tuple[int, int]  # (MAV_RESULT, reason code)
Args = tuple[float, float, float, float, float, float, float]


def _i(x: float) -> int:
    """A command parameter as an integer; NaN (\"unset\") and infinities become 0."""
    return round(x) if math.isfinite(x) else 0


def _params(msg: Any) -> Args:
    if msg.get_type() == "COMMAND_INT":
        return (msg.param1, msg.param2, msg.param3, msg.param4, msg.x * 1e-7, msg.y * 1e-7,
                msg.z)  # fmt: skip
    return (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)


def handle(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    if msg.target_system not in (0, v.mav.srcSystem):
        return []
    fn = COMMANDS.get(msg.command)
    extra: list[Any] = []
    if fn is None:
        result, code = UNSUPPORTED, 0
    else:
        result, code = fn(v, _params(msg), now, extra)
    acks = [v.mav.command_ack_encode(msg.command, r, 0, c, msg.get_srcSystem(),
                                     msg.get_srcComponent())
            for r, c in _answers(v, msg.command, result, code)]  # fmt: skip
    return [*acks, *extra]


def _answers(v: SimVehicle, command: int, result: int, code: int) -> list[Result]:
    """PX4 answers DO_SET_MODE twice, ACCEPTED at once and then its commander's result (SITL,
    measured: ACCEPTED, then TEMPORARILY_REJECTED for an OFFBOARD it refuses)."""
    if v.flavor == "px4" and command == M.MAV_CMD_DO_SET_MODE:
        return [(ACCEPTED, 0), (result, code)]
    return [(result, code)]


def handle_set_mode(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    if msg.target_system not in (0, v.mav.srcSystem):
        return []
    reason = v.set_custom_mode(msg.custom_mode, now)
    result = ACCEPTED
    if reason:
        v.say(reason, M.MAV_SEVERITY_WARNING)
        result = DENIED
    return [v.mav.command_ack_encode(M.MAVLINK_MSG_ID_SET_MODE, result)]


def _refuse(v: SimVehicle, text: str, result: int, code: int) -> Result:
    v.say(text, M.MAV_SEVERITY_CRITICAL)
    return result, code


def arm_disarm(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    f = v.flight
    force = _i(a[1]) == FORCE_MAGIC
    if a[0] < 0.5:
        if f.armed and not f.landed and not force:
            return _refuse(v, "Disarm refused: not landed", DENIED, NOT_LANDED)
        if f.armed:
            f.disarm("commanded")
        return ACCEPTED, 0
    if f.armed:
        return ACCEPTED, 0
    reason = v.arm_failure(now)
    if reason and not (force and v.flavor == "px4"):
        code = INTERLOCK if "Interlock" in reason else (BAD_MODE if "ode" in reason else NOT_READY)
        if v.flavor == "ardupilot":
            return _refuse(v, reason, FAILED, code)
        # PX4 (SITL, measured): the failing check's own text, then the refusal in two chunks
        # and COMMAND_ACK TEMPORARILY_REJECTED
        v.say(reason, M.MAV_SEVERITY_CRITICAL)
        return _refuse(v, PX4_ARMING_DENIED, TEMP, code)
    f.arm(now)
    v.say("Arming motors" if v.flavor == "ardupilot" else "Armed by external command")
    return ACCEPTED, 0


def takeoff(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    f = v.flight
    if not f.armed:
        return _refuse(v, "Takeoff refused: not armed", DENIED, NOT_ARMED)
    if not f.landed:
        return _refuse(v, "Takeoff refused: already flying", DENIED, NOT_LANDED)
    if v.flavor == "ardupilot":
        if f.behaviour != modes.GUIDED:
            return _refuse(v, "Takeoff refused: not in GUIDED", DENIED, BAD_MODE)
        if not f.interlock:
            return _refuse(v, "Takeoff refused: motor interlock disabled", DENIED, INTERLOCK)
        alt = a[6]
        if not alt > 0:
            return _refuse(v, "Takeoff refused: bad altitude", DENIED, BAD_VALUE)
        f.takeoff(alt)
        if not f.rotor.runup_complete:
            v.say("Takeoff: waiting for rotor run-up")
        return ACCEPTED, 0
    alt = v.params["MIS_TAKEOFF_ALT"] if math.isnan(a[6]) else a[6] - v.home[2]
    if not alt > 0:
        return _refuse(v, "Takeoff refused: bad altitude", DENIED, BAD_VALUE)
    v.set_mode("AUTO.TAKEOFF", now)
    f.takeoff(alt)
    return ACCEPTED, 0


def land(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    reason = v.set_mode(v.modes.name_for(modes.LAND), now)
    return _refuse(v, reason, DENIED, BAD_MODE) if reason else (ACCEPTED, 0)


def rtl(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    reason = v.set_mode(v.modes.name_for(modes.RTL), now)
    return _refuse(v, reason, DENIED, BAD_MODE) if reason else (ACCEPTED, 0)


def do_set_mode(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    custom = _i(a[1])
    if v.flavor == "px4":
        custom = modes.px4_custom_mode(_i(a[1]), _i(a[2]))
    reason = v.set_custom_mode(custom, now)
    refused = TEMP if v.flavor == "px4" else DENIED  # PX4: TEMPORARILY_REJECTED (SITL)
    return _refuse(v, reason, refused, BAD_MODE) if reason else (ACCEPTED, 0)


def gripper(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    if v.cargo is None:
        return _refuse(v, "Gripper: no deck to work on (deckhand sim heli --deck-from URL)",
                       FAILED, NOT_READY)  # fmt: skip
    if not v.cargo.deck.point_positions():
        return _refuse(v, "Gripper: no platform frames heard (--deck-from)", FAILED, NOT_READY)
    grab = _i(a[1]) == M.GRIPPER_ACTION_GRAB
    _ok, text = v.cargo.grab(v.hook()) if grab else v.cargo.release(v.hook())
    v.say(text)
    return ACCEPTED, 0


def reposition(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    f = v.flight
    if not f.armed or f.landed:
        return _refuse(v, "Reposition refused: not flying", DENIED, NOT_ARMED)
    lat, lon, alt = a[4], a[5], a[6]
    d = f.dyn
    n, e = (d.n, d.e) if math.isnan(lat) else flat_earth_offset(v.home[0], v.home[1], lat, lon)
    up = d.u if math.isnan(alt) else alt - v.home[2]
    yaw = None if math.isnan(a[3]) else math.radians(a[3])
    if v.flavor == "ardupilot":
        change = _i(a[1]) & M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
        if f.behaviour != modes.GUIDED:
            if not change:
                return _refuse(v, "Reposition refused: not in GUIDED", DENIED, BAD_MODE)
            v.set_mode("GUIDED", now)
        up = d.u if math.isnan(alt) else alt  # ArduPilot: COMMAND_INT frames relative to home
        f.setpoint = Setpoint(now, (n, e, up), None, None, yaw, None)
        return ACCEPTED, 0
    v.set_mode("AUTO.LOITER", now)
    f.enter(modes.HOLD)
    f._hold = (n, e, up, d.yaw if yaw is None else yaw)
    return ACCEPTED, 0


def message_interval(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    ok = v.streams.set_interval(_i(a[0]), a[1] if math.isfinite(a[1]) else 0.0)
    return (ACCEPTED, 0) if ok else (UNSUPPORTED, BAD_VALUE)


def request_message(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    from sim_vehicle.heli.mavlink_messages import BUILDERS

    builder = BUILDERS.get(_i(a[0]))
    if builder is None:
        return UNSUPPORTED, BAD_VALUE
    extra.append(builder(v, now))
    return ACCEPTED, 0


def autopilot_capabilities(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    return request_message(v, (M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0), now, extra)


def home_position(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    return request_message(v, (M.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0), now, extra)


def aux_function(v: SimVehicle, a: Args, now: float, extra: list[Any]) -> Result:
    if v.flavor != "ardupilot":
        return UNSUPPORTED, 0
    if _i(a[0]) != AUX_MOTOR_INTERLOCK:
        return UNSUPPORTED, BAD_VALUE
    engage = _i(a[1]) == 2
    v.failsafes.aux_interlock = engage
    v.flight.interlock = v.interlock_engaged(now)
    v.say("Motor interlock enabled" if engage else "Motor interlock disabled")
    return ACCEPTED, 0


COMMANDS: dict[int, Callable[[SimVehicle, Args, float, list[Any]], Result]] = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: arm_disarm,
    M.MAV_CMD_NAV_TAKEOFF: takeoff,
    M.MAV_CMD_NAV_LAND: land,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: rtl,
    M.MAV_CMD_DO_SET_MODE: do_set_mode,
    M.MAV_CMD_DO_GRIPPER: gripper,
    M.MAV_CMD_DO_REPOSITION: reposition,
    M.MAV_CMD_SET_MESSAGE_INTERVAL: message_interval,
    M.MAV_CMD_REQUEST_MESSAGE: request_message,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: autopilot_capabilities,
    M.MAV_CMD_GET_HOME_POSITION: home_position,
    M.MAV_CMD_DO_AUX_FUNCTION: aux_function,
}
