"""The parameter protocol over the real table, an empty mission, and TIMESYNC.

PARAM_VALUE carries every value as a float: ArduPilot casts integers to float, PX4 copies
their int32 bytes into the float (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE), coded by
``bridge.param_wire`` as the bridge codes them. Unknown names get no answer, as on both
autopilots.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.param_wire import from_wire, to_wire
from sim_vehicle.heli.params import ParamError

if TYPE_CHECKING:
    from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink


def _wire_value(v: SimVehicle, name: str) -> tuple[float, int]:
    return to_wire(v.params[name], v.params.is_integer(name), v.flavor)


def param_value(v: SimVehicle, name: str) -> Any:
    value, ptype = _wire_value(v, name)
    names = v.params.names()
    return v.mav.param_value_encode(
        name.encode("ascii"), value, ptype, len(names), names.index(name)
    )


def handle_param(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    kind = msg.get_type()
    if kind == "PARAM_REQUEST_LIST":
        return [param_value(v, n) for n in v.params.names()]
    if kind == "PARAM_REQUEST_READ":
        names = v.params.names()
        if msg.param_index >= 0:
            if msg.param_index < len(names):
                return [param_value(v, names[msg.param_index])]
            return []
        return [param_value(v, msg.param_id)] if msg.param_id in v.params else []
    if kind == "PARAM_SET":
        name = msg.param_id
        if name not in v.params:
            return []
        try:
            v.params.set(name, from_wire(msg.param_value, msg.param_type, v.flavor))
        except ParamError as exc:
            v.say(f"Param set failed: {exc}", M.MAV_SEVERITY_WARNING)
            return [param_value(v, name)]
        v.flight.ap.load()
        return [param_value(v, name)]
    return []


def handle_mission(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    """An autopilot without a stored mission: count 0, uploads and items refused politely."""
    kind = msg.get_type()
    sysid, compid = msg.get_srcSystem(), msg.get_srcComponent()
    mtype = getattr(msg, "mission_type", 0)
    if kind == "MISSION_REQUEST_LIST":
        return [v.mav.mission_count_encode(sysid, compid, 0, mtype)]
    if kind == "MISSION_CLEAR_ALL":
        return [v.mav.mission_ack_encode(sysid, compid, M.MAV_MISSION_ACCEPTED, mtype)]
    if kind == "MISSION_COUNT":
        result = M.MAV_MISSION_ACCEPTED if msg.count == 0 else M.MAV_MISSION_UNSUPPORTED
        return [v.mav.mission_ack_encode(sysid, compid, result, mtype)]
    if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
        return [v.mav.mission_ack_encode(sysid, compid, M.MAV_MISSION_INVALID_SEQUENCE, mtype)]
    if kind == "MISSION_SET_CURRENT":
        return [v.mav.mission_current_encode(0)]
    return []


def handle_timesync(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    if msg.tc1 != 0:
        return []
    return [v.mav.timesync_encode(int((now - v.boot_s) * 1e9), msg.ts1)]


MISSION_TYPES = ("MISSION_REQUEST_LIST", "MISSION_CLEAR_ALL", "MISSION_COUNT",
                 "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_SET_CURRENT")  # fmt: skip
PARAM_TYPES = ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET")
