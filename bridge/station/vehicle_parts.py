"""The vehicle state's parts: one frozen value per kind of vehicle message, in SI units.

``bridge.station.vehicle_state.interpret`` makes them from MAVLink messages (the one place the
wire fields are read); the station publishes them, the mission maps them to its events
(``bridge.mission.vehicle_events``) and the console draws them. Each is stamped ``t``, the
arrival time of the message it came from.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from bridge.modes import MAV_AUTOPILOT_PX4
from bridge.station.addressing import addressed

#: Estimator flags (EKF_STATUS_REPORT and ESTIMATOR_STATUS share the bits).
EKF_ATTITUDE: Final = 1
EKF_VELOCITY_HORIZ: Final = 2
EKF_POS_HORIZ_ABS: Final = 16
EKF_POS_VERT_ABS: Final = 32
EKF_CONST_POS_MODE: Final = 128
#: ESTIMATOR_GPS_GLITCH in ESTIMATOR_STATUS, EKF_UNINITIALIZED in EKF_STATUS_REPORT: bad in both.
EKF_GPS_GLITCH: Final = 1024
EKF_NEEDED: Final = EKF_ATTITUDE | EKF_VELOCITY_HORIZ | EKF_POS_HORIZ_ABS
EKF_BAD: Final = EKF_CONST_POS_MODE | EKF_GPS_GLITCH
#: What ArduPilot's pre-arm check wants of the EKF: also absolute vertical position.
EKF_READY: Final = EKF_NEEDED | EKF_POS_VERT_ABS
#: MAV_SYS_STATUS_PREARM_CHECK in SYS_STATUS: present when the autopilot runs pre-arm checks,
#: healthy while they pass (ArduPilot's AP_Arming sets it once a second while disarmed).
PREARM_CHECK: Final = 0x10000000
#: MAV_RESULT_ACCEPTED and MAV_RESULT_IN_PROGRESS: the command is being carried out.
ACCEPTED_RESULTS: Final = frozenset({0, 5})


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
    """SYS_STATUS: the battery, and whether the pre-arm checks pass (``prearm_ok``; None when
    the vehicle does not report them: MAV_SYS_STATUS_PREARM_CHECK not present)."""

    voltage_v: float | None
    current_a: float | None
    remaining_pct: int | None
    t: float
    prearm_ok: bool | None = None


@dataclass(frozen=True, slots=True)
class Estimator:
    """EKF_STATUS_REPORT (ArduPilot) or ESTIMATOR_STATUS (PX4) flags; ``source`` says which."""

    flags: int
    t: float
    source: str = "EKF_STATUS_REPORT"

    @property
    def position_ok(self) -> bool:
        """Attitude, horizontal velocity and absolute position good, no glitch."""
        return (self.flags & EKF_NEEDED) == EKF_NEEDED and not self.flags & EKF_BAD

    @property
    def ready(self) -> bool:
        """Ready to arm (ArduPilot's pre-arm): ``position_ok`` and absolute vertical position."""
        return self.position_ok and bool(self.flags & EKF_POS_VERT_ABS)


@dataclass(frozen=True, slots=True)
class StatusText:
    severity: int
    text: str
    t: float


@dataclass(frozen=True, slots=True)
class VehicleAck:
    """COMMAND_ACK: the MAV_CMD answered, its MAV_RESULT, and whom the answer is for."""

    command: int
    result: int
    target_system: int
    target_component: int
    t: float

    @property
    def accepted(self) -> bool:
        return self.result in ACCEPTED_RESULTS

    def addressed_to(self, to: tuple[int, int] | None) -> bool:
        """Whether the answer is for ``to`` (system, component; 0 is everyone); True without."""
        return addressed(self.target_system, self.target_component, to)


@dataclass(frozen=True, slots=True)
class ParamValue:
    """PARAM_VALUE: one parameter's name and value (as the float the message carries: see
    ``bridge.param_wire`` for what an integer's float means) and its MAV_PARAM_TYPE."""

    name: str
    value: float
    t: float
    param_type: int = 9  # MAV_PARAM_TYPE_REAL32


@dataclass(frozen=True, slots=True)
class SystemTime:
    """SYSTEM_TIME: the autopilot's UTC clock, GPS-disciplined on ArduPilot and PX4 (see
    ``bridge.guidance.latency``); ``unix_s`` None while the autopilot has no time (0)."""

    unix_s: float | None
    t: float


#: What one vehicle message means, as ``interpret`` and ``VehicleState.update`` give it.
VehicleUpdate = (
    Heartbeat
    | Position
    | Attitude
    | Gps
    | Battery
    | Estimator
    | StatusText
    | VehicleAck
    | ParamValue
    | SystemTime
)
