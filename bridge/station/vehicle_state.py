"""The helicopter's state from its MAVLink messages, sans-IO: ``update(msg, now)``.

One ``VehicleState`` follows one vehicle, pinned by (system, component): the first HEARTBEAT
from a real autopilot (not a ground station, gimbal, ADS-B receiver or companion computer,
not MAV_AUTOPILOT_INVALID) pins both, or the ``system_id`` given pins the system and its first
autopilot HEARTBEAT the component. ``origin(msg)`` says where a message stands: ``vehicle``
(the pinned one; a HEARTBEAT that pins is one), ``foreign`` (another system, once the system
is pinned), or ``unpinned`` (nothing pinned yet, or another component of the pinned system).
Only the vehicle's messages change the state. Each part is a frozen value stamped with the arrival
time of the message it came from; ``snapshot(now)`` adds the heartbeat's age and whether it is
lost (older than ``heartbeat_timeout_s``, by default ``HEARTBEAT_TIMEOUT_S``, 3 s: three missed
1 Hz heartbeats, the ArduPilot and QGroundControl convention; the station's and the mission's
configurations take their defaults from it).

This is the one place a MAVLink message from the vehicle becomes meaning: ``interpret(msg, t)``
turns a message into its typed part (``VehicleUpdate``: Heartbeat with armed and mode name,
Position, Attitude, Gps, Battery with the pre-arm health, Estimator with its readiness,
StatusText, VehicleAck, ParamValue, SystemTime; the values are defined in
``bridge.station.vehicle_parts`` and re-exported here) or None,
and ``update(msg, t)`` returns the part it took. Wire units become SI and degrees here, once.
The station publishes the part with the message (``VehicleMessage.update``); the mission's
events are a mapping of these parts (``bridge.mission.vehicle_events``), and the console reads the
parts and the state, never the wire fields.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final, Literal

from bridge.modes import mode_name
from bridge.station.vehicle_parts import (
    ACCEPTED_RESULTS,
    EKF_ATTITUDE,
    EKF_BAD,
    EKF_CONST_POS_MODE,
    EKF_GPS_GLITCH,
    EKF_NEEDED,
    EKF_POS_HORIZ_ABS,
    EKF_POS_VERT_ABS,
    EKF_READY,
    EKF_VELOCITY_HORIZ,
    PREARM_CHECK,
    Attitude,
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
)

__all__ = [
    "ACCEPTED_RESULTS",
    "EKF_ATTITUDE",
    "EKF_BAD",
    "EKF_CONST_POS_MODE",
    "EKF_GPS_GLITCH",
    "EKF_NEEDED",
    "EKF_POS_HORIZ_ABS",
    "EKF_POS_VERT_ABS",
    "EKF_READY",
    "EKF_VELOCITY_HORIZ",
    "PREARM_CHECK",
    "Attitude",
    "Battery",
    "Estimator",
    "Gps",
    "Heartbeat",
    "ParamValue",
    "Position",
    "StatusText",
    "SystemTime",
    "VehicleAck",
    "VehicleSnapshot",
    "VehicleState",
    "VehicleUpdate",
    "interpret",
]

MAV_TYPE_GCS: Final = 6
MAV_AUTOPILOT_INVALID: Final = 8
#: HEARTBEAT types that are not the vehicle itself, whatever autopilot they name.
NOT_VEHICLES: Final = frozenset({MAV_TYPE_GCS, 18, 26, 27})  # + onboard controller, gimbal, ADS-B
MAV_MODE_FLAG_SAFETY_ARMED: Final = 128
UINT16_MAX: Final = 0xFFFF
#: Three missed 1 Hz heartbeats: the vehicle is lost (the station's and the mission's default).
HEARTBEAT_TIMEOUT_S: Final = 3.0


@dataclass(frozen=True, slots=True)
class VehicleSnapshot:
    """Everything known about the vehicle at ``t``; parts are None until first heard."""

    t: float
    heartbeat: Heartbeat | None
    heartbeat_age_s: float | None
    heartbeat_lost: bool
    position: Position | None
    attitude: Attitude | None
    gps: Gps | None
    battery: Battery | None
    estimator: Estimator | None
    status_texts: tuple[StatusText, ...]
    acks: tuple[VehicleAck, ...] = ()

    @property
    def mode(self) -> str | None:
        return None if self.heartbeat is None else self.heartbeat.mode

    @property
    def armed(self) -> bool:
        return self.heartbeat is not None and self.heartbeat.armed


Origin = Literal["vehicle", "foreign", "unpinned"]


def is_autopilot_heartbeat(msg: Any) -> bool:
    """A HEARTBEAT from a vehicle's autopilot (what may pin the vehicle)."""
    return (
        msg.get_type() == "HEARTBEAT"
        and msg.type not in NOT_VEHICLES
        and msg.autopilot != MAV_AUTOPILOT_INVALID
    )


def _opt(value: int, unknown: int, scale: float = 1.0) -> float | None:
    return None if value == unknown else value * scale


def _heartbeat(msg: Any, now: float) -> Heartbeat | None:
    if not is_autopilot_heartbeat(msg):
        return None  # a ground station's, a gimbal's...: says nothing of the vehicle
    return Heartbeat(
        system=msg.get_srcSystem(),
        component=msg.get_srcComponent(),
        mav_type=msg.type,
        autopilot=msg.autopilot,
        base_mode=msg.base_mode,
        custom_mode=msg.custom_mode,
        system_status=msg.system_status,
        mode=mode_name(msg.autopilot, msg.base_mode, msg.custom_mode),
        armed=bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED),
        t=now,
    )


def _position(msg: Any, now: float) -> Position:
    return Position(
        lat_deg=msg.lat / 1e7,
        lon_deg=msg.lon / 1e7,
        alt_msl_m=msg.alt / 1000.0,
        alt_rel_m=msg.relative_alt / 1000.0,
        v_north_m_s=msg.vx / 100.0,
        v_east_m_s=msg.vy / 100.0,
        v_down_m_s=msg.vz / 100.0,
        heading_deg=_opt(msg.hdg, UINT16_MAX, 0.01),
        t=now,
    )


def _attitude(msg: Any, now: float) -> Attitude:
    d = math.degrees
    return Attitude(
        d(msg.roll), d(msg.pitch), d(msg.yaw),
        d(msg.rollspeed), d(msg.pitchspeed), d(msg.yawspeed), now,
    )  # fmt: skip


def _gps(msg: Any, now: float) -> Gps:
    sats = None if msg.satellites_visible == 255 else int(msg.satellites_visible)
    return Gps(
        fix_type=msg.fix_type,
        lat_deg=msg.lat / 1e7,
        lon_deg=msg.lon / 1e7,
        alt_m=msg.alt / 1000.0,
        satellites=sats,
        hdop=_opt(msg.eph, UINT16_MAX, 0.01),
        t=now,
    )


def _sys_status(msg: Any, now: float) -> Battery:
    present = bool(msg.onboard_control_sensors_present & PREARM_CHECK)
    return Battery(
        voltage_v=_opt(msg.voltage_battery, UINT16_MAX, 0.001),
        current_a=_opt(msg.current_battery, -1, 0.01),
        remaining_pct=None if msg.battery_remaining < 0 else int(msg.battery_remaining),
        t=now,
        prearm_ok=bool(msg.onboard_control_sensors_health & PREARM_CHECK) if present else None,
    )


def _estimator(msg: Any, now: float) -> Estimator:
    return Estimator(int(msg.flags), now, msg.get_type())


def _statustext(msg: Any, now: float) -> StatusText:
    text = msg.text
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    return StatusText(int(msg.severity), text.rstrip("\x00"), now)


def _param_value(msg: Any, now: float) -> ParamValue:
    name = msg.param_id
    if isinstance(name, bytes):
        name = name.decode("ascii", "replace")
    return ParamValue(name.rstrip("\x00"), float(msg.param_value), now, int(msg.param_type))


def _system_time(msg: Any, now: float) -> SystemTime:
    usec = msg.time_unix_usec
    return SystemTime(usec / 1e6 if usec > 0 else None, now)


def _ack(msg: Any, now: float) -> VehicleAck:
    return VehicleAck(
        int(msg.command), int(msg.result), int(msg.target_system), int(msg.target_component), now
    )


_INTERPRETERS: Final[dict[str, Callable[[Any, float], VehicleUpdate | None]]] = {
    "HEARTBEAT": _heartbeat,
    "GLOBAL_POSITION_INT": _position,
    "ATTITUDE": _attitude,
    "GPS_RAW_INT": _gps,
    "SYS_STATUS": _sys_status,
    "EKF_STATUS_REPORT": _estimator,
    "ESTIMATOR_STATUS": _estimator,
    "STATUSTEXT": _statustext,
    "COMMAND_ACK": _ack,
    "PARAM_VALUE": _param_value,
    "SYSTEM_TIME": _system_time,
}


def interpret(msg: Any, now: float) -> VehicleUpdate | None:
    """What a pymavlink message says of the vehicle, stamped ``now``; None for the rest.

    Pure: it does not ask who sent the message (``VehicleState.origin`` does).
    """
    fn = _INTERPRETERS.get(msg.get_type())
    return None if fn is None else fn(msg, now)


class VehicleState:
    """Folds one vehicle's MAVLink messages into its current state."""

    def __init__(
        self,
        system_id: int | None = None,
        heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S,
        texts: int = 20,
    ) -> None:
        self.system_id = system_id
        self.component_id: int | None = None
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.heartbeat: Heartbeat | None = None
        self.position: Position | None = None
        self.attitude: Attitude | None = None
        self.gps: Gps | None = None
        self.battery: Battery | None = None
        self.estimator: Estimator | None = None
        self.status_texts: deque[StatusText] = deque(maxlen=texts)
        self.acks: deque[VehicleAck] = deque(maxlen=texts)
        self.params: dict[str, ParamValue] = {}

    @property
    def pinned(self) -> tuple[int, int] | None:
        """The (system, component) this state follows, once both are known."""
        if self.system_id is None or self.component_id is None:
            return None
        return self.system_id, self.component_id

    def origin(self, msg: Any) -> Origin:
        """Where ``msg`` comes from; an autopilot HEARTBEAT pins what is not pinned yet."""
        system, component = msg.get_srcSystem(), msg.get_srcComponent()
        unpinned = self.component_id is None and self.system_id in (None, system)
        if unpinned and is_autopilot_heartbeat(msg):
            self.system_id, self.component_id = system, component
        if self.system_id is None:
            return "unpinned"
        if system != self.system_id:
            return "foreign"
        return "vehicle" if component == self.component_id else "unpinned"

    def update(self, msg: Any, now: float) -> VehicleUpdate | None:
        """Take one pymavlink message: the part of this vehicle's state it changed, or None
        (another system's or component's message, or one that says nothing of the vehicle)."""
        if self.origin(msg) != "vehicle":
            return None
        part = interpret(msg, now)
        match part:
            case Heartbeat():
                self.heartbeat = part
            case Position():
                self.position = part
            case Attitude():
                self.attitude = part
            case Gps():
                self.gps = part
            case Battery():
                self.battery = part
            case Estimator():
                self.estimator = part
            case StatusText():
                self.status_texts.append(part)
            case VehicleAck():
                self.acks.append(part)
            case ParamValue():
                self.params[part.name] = part
        return part

    def heartbeat_age_s(self, now: float) -> float | None:
        return None if self.heartbeat is None else now - self.heartbeat.t

    def heartbeat_lost(self, now: float) -> bool:
        """No heartbeat yet, or the last one older than the timeout."""
        age = self.heartbeat_age_s(now)
        return age is None or age > self.heartbeat_timeout_s

    def snapshot(self, now: float) -> VehicleSnapshot:
        return VehicleSnapshot(
            t=now,
            heartbeat=self.heartbeat,
            heartbeat_age_s=self.heartbeat_age_s(now),
            heartbeat_lost=self.heartbeat_lost(now),
            position=self.position,
            attitude=self.attitude,
            gps=self.gps,
            battery=self.battery,
            estimator=self.estimator,
            status_texts=tuple(self.status_texts),
            acks=tuple(self.acks),
        )
