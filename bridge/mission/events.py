"""What the mission hears: platform frames, vehicle state, acknowledgements, operator actions.

The station turns link messages into these (``bridge.mission.vehicle_events`` does it for
pymavlink messages); the mission never sees a wire format.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from bridge.guidance.track import TARGETS_WIRE_BYTES
from protocol.messages import Status, Survey, Targets

GripperAction = Literal["grab", "release"]
AckedCommand = Literal[
    "mode", "arm", "disarm", "interlock", "takeoff", "gripper", "land", "return", "streams"
]
OperatorKind = Literal["start", "pause", "resume", "skip", "abort"]


@dataclass(frozen=True, slots=True)
class TargetsIn:
    """A TARGETS frame with its arrival stamp and its size on the wire."""

    targets: Targets
    arrival_s: float
    n_bytes: int = TARGETS_WIRE_BYTES


@dataclass(frozen=True, slots=True)
class StatusIn:
    """A platform STATUS (GPS quality, survey id, flags, deck altitude from the antenna), with
    its arrival stamp (None: when it is handled)."""

    status: Status
    arrival_s: float | None = None


@dataclass(frozen=True, slots=True)
class GpsTime:
    """GPS time (seconds since the GPS epoch) as read at station time ``station_s``: the
    autopilot's SYSTEM_TIME at its arrival, or the station's synchronised wall clock."""

    gps_s: float
    station_s: float


@dataclass(frozen=True, slots=True)
class SurveyIn:
    """The survey the station holds (uploaded to the platform): its id and body offsets."""

    survey: Survey


@dataclass(frozen=True, slots=True)
class VehicleHeartbeat:
    """The helicopter's HEARTBEAT: armed, and its mode by name (GUIDED, OFFBOARD, LAND...)."""

    armed: bool
    mode: str


@dataclass(frozen=True, slots=True)
class VehiclePosition:
    """The helicopter's position (altitude above mean sea level) and velocity (NED)."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    v_north_m_s: float = 0.0
    v_east_m_s: float = 0.0
    v_down_m_s: float = 0.0


@dataclass(frozen=True, slots=True)
class VehicleGps:
    """The helicopter's own GPS fix type (MAVLink GPS_FIX_TYPE) and satellites."""

    fix_type: int
    satellites: int = 0


@dataclass(frozen=True, slots=True)
class VehicleEkf:
    """Whether the autopilot's estimator is ready to fly (from EKF_STATUS_REPORT flags)."""

    ready: bool


@dataclass(frozen=True, slots=True)
class VehiclePrearm:
    """Whether the autopilot's pre-arm checks pass (SYS_STATUS, MAV_SYS_STATUS_PREARM_CHECK)."""

    ok: bool


@dataclass(frozen=True, slots=True)
class VehicleParam:
    """A parameter the vehicle reported (PARAM_VALUE), such as H_RSC_RUNUP_TIME."""

    name: str
    value: float


@dataclass(frozen=True, slots=True)
class VehicleText:
    """A STATUSTEXT from the helicopter."""

    text: str
    severity: int = 6


@dataclass(frozen=True, slots=True)
class CommandAck:
    """A COMMAND_ACK, by the kind of mission command it answers, and whether it was accepted."""

    command: AckedCommand
    accepted: bool
    detail: str = ""


@dataclass(frozen=True, slots=True)
class GripperOutcome:
    """What became of a grab or a release (from STATUSTEXT or a gripper's own report)."""

    action: GripperAction
    success: bool
    detail: str = ""


@dataclass(frozen=True, slots=True)
class OperatorAction:
    """An operator's command: start, pause (hold), resume, skip (the current bucket), abort."""

    kind: OperatorKind


Event = (
    TargetsIn
    | StatusIn
    | GpsTime
    | SurveyIn
    | VehicleHeartbeat
    | VehiclePosition
    | VehicleGps
    | VehicleEkf
    | VehiclePrearm
    | VehicleParam
    | VehicleText
    | CommandAck
    | GripperOutcome
    | OperatorAction
)
