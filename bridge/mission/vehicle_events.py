"""The vehicle state's typed parts as mission events: the mission never sees a wire format.

The meaning of a MAVLink message is the vehicle state's (``bridge.station.vehicle_state.interpret``,
which the station applies once per message and publishes as ``VehicleMessage.update``); this
module only maps those parts to the mission's events, with no field decoding of its own:

- ``Heartbeat`` -> ``VehicleHeartbeat`` (armed, and the mode by the flavour's own name,
  ``bridge.modes.flavor_mode_name``: GUIDED, OFFBOARD, AUTO.LAND);
- ``Position`` -> ``VehiclePosition``; ``Gps`` -> ``VehicleGps`` (0 satellites when unknown);
- ``Estimator`` from EKF_STATUS_REPORT -> ``VehicleEkf`` (``Estimator.ready``);
- ``VehicleAck`` for a mission command -> ``CommandAck``: given ``to`` (our system and
  component), an answer addressed to another ground station (target not 0 and not ours) gives
  no event: it answers someone else's command;
- ``StatusText`` -> ``VehicleText``;
- ``Battery`` from SYS_STATUS -> ``VehiclePrearm`` when the vehicle reports its pre-arm checks
  (MAV_SYS_STATUS_PREARM_CHECK present); ``ParamValue`` -> ``VehicleParam``;
- ``SystemTime`` with a time -> ``GpsTime`` (UTC to GPS time, stamped with the arrival): the
  GPS clock of the platform link's latency estimate.

``mission_events(part, flavor, to)`` is the mapping; ``events_from_mavlink(msg, flavor, to,
now)`` interprets a message first (for loops without a station, such as the simulator tests).
Which system is the vehicle, and whether the values are sane, the station has checked before
(``VehicleMessage.trusted``).
"""

from __future__ import annotations

from typing import Any, Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.guidance.latency import gps_time_s
from bridge.mission.events import (
    AckedCommand,
    CommandAck,
    Event,
    GpsTime,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehicleParam,
    VehiclePosition,
    VehiclePrearm,
    VehicleText,
)
from bridge.modes import flavor_mode_name
from bridge.param_wire import from_wire
from bridge.station.vehicle_state import (
    EKF_READY,
    Battery,
    Estimator,
    Gps,
    Heartbeat,
    ParamValue,
    Position,
    StatusText,
    SystemTime,
    VehicleAck,
    VehicleUpdate,
    interpret,
)

__all__ = ["ACKED", "EKF_READY", "events_from_mavlink", "mission_events"]

#: The MAV_CMDs the mission sends, by the mission's name for their acknowledgements.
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


def mission_events(
    part: VehicleUpdate | None, flavor: str, to: tuple[int, int] | None = None
) -> list[Event]:
    """The mission events one part of the vehicle state carries (empty for the rest)."""
    match part:
        case Heartbeat():
            return [VehicleHeartbeat(part.armed, flavor_mode_name(flavor, part.custom_mode))]
        case Position():
            p = part
            return [VehiclePosition(p.lat_deg, p.lon_deg, p.alt_msl_m,
                                    p.v_north_m_s, p.v_east_m_s, p.v_down_m_s)]  # fmt: skip
        case Gps():
            return [VehicleGps(part.fix_type, part.satellites or 0)]
        case Estimator() if part.source == "EKF_STATUS_REPORT":
            return [VehicleEkf(part.ready)]
        case VehicleAck():
            acked = ACKED.get(part.command)
            if acked is None or not part.addressed_to(to):
                return []
            detail = "" if part.accepted else f"MAV_RESULT {part.result}"
            return [CommandAck(acked, part.accepted, detail)]
        case StatusText():
            return [VehicleText(part.text, part.severity)]
        case SystemTime() if part.unix_s is not None:
            return [GpsTime(gps_time_s(part.unix_s), part.t)]
        case Battery() if part.prearm_ok is not None:
            return [VehiclePrearm(part.prearm_ok)]
        case ParamValue():
            return [VehicleParam(part.name, from_wire(part.value, part.param_type, flavor))]
    return []


def events_from_mavlink(
    msg: Any, flavor: str, to: tuple[int, int] | None = None, now: float = 0.0
) -> list[Event]:
    """The mission events a pymavlink message carries (an empty list for the rest), as if it
    arrived at ``now``."""
    return mission_events(interpret(msg, now), flavor, to)
