"""What the mission asks for: typed commands, free of any MAVLink backend.

``bridge.mission.mavlink_adapter`` turns them into pymavlink messages; another backend (MAVSDK)
can turn the same commands into its own calls. ``Record`` is not sent anywhere: it is the
mission's state changes and alarms, for the recorder and the console.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from bridge.guidance.setpoint import SetPoint

FlightMode = Literal["guided", "follow", "hold", "return", "land"]
#: ``alarm`` raises an alarm, ``cleared`` ends a held one (``bridge.mission.alarms``).
RecordKind = Literal["state", "alarm", "cleared", "info", "operator"]

#: Streams a traditional ArduPilot helicopter must be asked for (it sends none by default).
DEFAULT_STREAMS: tuple[tuple[str, float], ...] = (
    ("HEARTBEAT", 1.0),
    ("GLOBAL_POSITION_INT", 20.0),
    ("GPS_RAW_INT", 5.0),
    ("EKF_STATUS_REPORT", 2.0),
    ("SYS_STATUS", 1.0),
    ("ATTITUDE", 10.0),
    ("HOME_POSITION", 0.5),
    ("SYSTEM_TIME", 1.0),  # GPS time at the station: the platform link's latency estimate
)


@dataclass(frozen=True, slots=True)
class RequestStreams:
    """Ask for messages at rates: (MAVLink message name, Hz)."""

    streams: tuple[tuple[str, float], ...] = DEFAULT_STREAMS


@dataclass(frozen=True, slots=True)
class SetMode:
    """Change flight mode. ``guided`` is GUIDED on ArduPilot and OFFBOARD on PX4; ``follow``
    the autopilot's own follow mode (ArduPilot FOLLOW, PX4 AUTO.FOLLOW_TARGET)."""

    mode: FlightMode


@dataclass(frozen=True, slots=True)
class Arm:
    """Arm the motors."""


@dataclass(frozen=True, slots=True)
class Disarm:
    """Disarm (on the ground)."""


@dataclass(frozen=True, slots=True)
class MotorInterlock:
    """ArduPilot heli motor interlock: MAV_CMD_DO_AUX_FUNCTION, function 32 (low or high)."""

    enabled: bool


@dataclass(frozen=True, slots=True)
class ReadParam:
    """Ask the vehicle for one parameter's value (PARAM_REQUEST_READ by name)."""

    name: str


@dataclass(frozen=True, slots=True)
class WriteParam:
    """Set one of the vehicle's parameters (PARAM_SET, answered by its PARAM_VALUE): an INT32
    one when ``integer`` (PX4's enums), else REAL32."""

    name: str
    value: float
    integer: bool = False


@dataclass(frozen=True, slots=True)
class Takeoff:
    """Climb to ``alt_m`` above the take-off point (``alt_amsl_m`` above mean sea level).

    ArduPilot takes the relative height, PX4 the altitude above mean sea level.
    """

    alt_m: float
    alt_amsl_m: float


@dataclass(frozen=True, slots=True)
class SendSetPoint:
    """Stream one position + velocity + yaw set-point."""

    setpoint: SetPoint


@dataclass(frozen=True, slots=True)
class Gripper:
    """MAV_CMD_DO_GRIPPER: grab or release."""

    grab: bool


@dataclass(frozen=True, slots=True)
class Land:
    """Land where the helicopter is."""


@dataclass(frozen=True, slots=True)
class ReturnHome:
    """The autopilot's own return to launch."""


@dataclass(frozen=True, slots=True)
class Record:
    """A state change, an alarm raised or cleared, a note or an operator action, stamped with
    the mission's ``now``."""

    time_s: float
    kind: RecordKind
    name: str
    detail: str = ""


Command = (
    RequestStreams
    | SetMode
    | Arm
    | Disarm
    | MotorInterlock
    | ReadParam
    | WriteParam
    | Takeoff
    | SendSetPoint
    | Gripper
    | Land
    | ReturnHome
    | Record
)
