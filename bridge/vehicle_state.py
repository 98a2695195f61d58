"""The helicopter's state from its MAVLink messages, sans-IO: ``update(msg, now)``.

One ``VehicleState`` follows one vehicle, pinned by (system, component): the first HEARTBEAT
from a real autopilot (not a ground station, gimbal, ADS-B receiver or companion computer,
not MAV_AUTOPILOT_INVALID) pins both, or the ``system_id`` given pins the system and its first
autopilot HEARTBEAT the component. ``origin(msg)`` says where a message stands: ``vehicle``
(the pinned one; a HEARTBEAT that pins is one), ``foreign`` (another system, once the system
is pinned), or ``unpinned`` (nothing pinned yet, or another component of the pinned system).
Only the vehicle's messages change the state. Each part is a frozen value stamped with the arrival
time of the message it came from; ``snapshot(now)`` adds the heartbeat's age and whether it is
lost (older than ``heartbeat_timeout_s``, default 3 s: three missed 1 Hz heartbeats, the
ArduPilot and QGroundControl convention). Wire units become SI and degrees here, once.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any, Final, Literal

from bridge.modes import MAV_AUTOPILOT_PX4, mode_name

MAV_TYPE_GCS: Final = 6
MAV_AUTOPILOT_INVALID: Final = 8
#: HEARTBEAT types that are not the vehicle itself, whatever autopilot they name.
NOT_VEHICLES: Final = frozenset({MAV_TYPE_GCS, 18, 26, 27})  # + onboard controller, gimbal, ADS-B
MAV_MODE_FLAG_SAFETY_ARMED: Final = 128
#: Estimator flags (EKF_STATUS_REPORT and ESTIMATOR_STATUS share the bits).
EKF_ATTITUDE: Final = 1
EKF_VELOCITY_HORIZ: Final = 2
EKF_POS_HORIZ_ABS: Final = 16
EKF_CONST_POS_MODE: Final = 128
EKF_GPS_GLITCH: Final = 1024
_EKF_NEEDED: Final = EKF_ATTITUDE | EKF_VELOCITY_HORIZ | EKF_POS_HORIZ_ABS
_EKF_BAD: Final = EKF_CONST_POS_MODE | EKF_GPS_GLITCH
UINT16_MAX: Final = 0xFFFF


@dataclass(frozen=True, slots=True)
class Heartbeat:
    system: int
    component: int
    mav_type: int
    autopilot: int
    base_mode: int
    custom_mode: int
    system_status: int
    mode: str
    armed: bool
    t: float

    @property
    def is_px4(self) -> bool:
        return self.autopilot == MAV_AUTOPILOT_PX4


@dataclass(frozen=True, slots=True)
class Position:
    """GLOBAL_POSITION_INT: the fused position; heading None when unknown."""

    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    alt_rel_m: float
    v_north_m_s: float
    v_east_m_s: float
    v_down_m_s: float
    heading_deg: float | None
    t: float


@dataclass(frozen=True, slots=True)
class Attitude:
    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    roll_rate_deg_s: float
    pitch_rate_deg_s: float
    yaw_rate_deg_s: float
    t: float


@dataclass(frozen=True, slots=True)
class Gps:
    """GPS_RAW_INT: the receiver's own fix (GPS_FIX_TYPE numbers); None where unknown."""

    fix_type: int
    lat_deg: float
    lon_deg: float
    alt_m: float
    satellites: int | None
    hdop: float | None
    t: float


@dataclass(frozen=True, slots=True)
class Battery:
    voltage_v: float | None
    current_a: float | None
    remaining_pct: int | None
    t: float


@dataclass(frozen=True, slots=True)
class Estimator:
    """EKF_STATUS_REPORT (ArduPilot) or ESTIMATOR_STATUS (PX4) flags."""

    flags: int
    t: float

    @property
    def position_ok(self) -> bool:
        """Attitude, horizontal velocity and absolute position good, no glitch."""
        return (self.flags & _EKF_NEEDED) == _EKF_NEEDED and not self.flags & _EKF_BAD


@dataclass(frozen=True, slots=True)
class StatusText:
    severity: int
    text: str
    t: float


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


class VehicleState:
    """Folds one vehicle's MAVLink messages into its current state."""

    def __init__(
        self, system_id: int | None = None, heartbeat_timeout_s: float = 3.0, texts: int = 20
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

    def update(self, msg: Any, now: float) -> bool:
        """Take one pymavlink message; True if it changed this vehicle's state."""
        if self.origin(msg) != "vehicle":
            return False
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            return self._heartbeat(msg, now)
        handler = _HANDLERS.get(kind)
        if handler is None:
            return False
        handler(self, msg, now)
        return True

    def _heartbeat(self, msg: Any, now: float) -> bool:
        if not is_autopilot_heartbeat(msg):
            return False
        self.heartbeat = Heartbeat(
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
        return True

    def _position(self, msg: Any, now: float) -> None:
        self.position = Position(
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

    def _attitude(self, msg: Any, now: float) -> None:
        d = math.degrees
        self.attitude = Attitude(
            d(msg.roll), d(msg.pitch), d(msg.yaw),
            d(msg.rollspeed), d(msg.pitchspeed), d(msg.yawspeed), now,
        )  # fmt: skip

    def _gps(self, msg: Any, now: float) -> None:
        sats = None if msg.satellites_visible == 255 else int(msg.satellites_visible)
        self.gps = Gps(
            fix_type=msg.fix_type,
            lat_deg=msg.lat / 1e7,
            lon_deg=msg.lon / 1e7,
            alt_m=msg.alt / 1000.0,
            satellites=sats,
            hdop=_opt(msg.eph, UINT16_MAX, 0.01),
            t=now,
        )

    def _sys_status(self, msg: Any, now: float) -> None:
        self.battery = Battery(
            voltage_v=_opt(msg.voltage_battery, UINT16_MAX, 0.001),
            current_a=_opt(msg.current_battery, -1, 0.01),
            remaining_pct=None if msg.battery_remaining < 0 else int(msg.battery_remaining),
            t=now,
        )

    def _estimator(self, msg: Any, now: float) -> None:
        self.estimator = Estimator(int(msg.flags), now)

    def _statustext(self, msg: Any, now: float) -> None:
        text = msg.text
        if isinstance(text, bytes):
            text = text.decode("utf-8", "replace")
        self.status_texts.append(StatusText(int(msg.severity), text.rstrip("\x00"), now))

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
        )


_HANDLERS: Final = {
    "GLOBAL_POSITION_INT": VehicleState._position,
    "ATTITUDE": VehicleState._attitude,
    "GPS_RAW_INT": VehicleState._gps,
    "SYS_STATUS": VehicleState._sys_status,
    "EKF_STATUS_REPORT": VehicleState._estimator,
    "ESTIMATOR_STATUS": VehicleState._estimator,
    "STATUSTEXT": VehicleState._statustext,
}
