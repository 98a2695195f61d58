"""A backend's events as the mission's events, so one mission runs on either backend.

``MissionEvents().convert(event)`` gives what ``bridge.mission.vehicle_events`` makes of the vehicle
state's reading of the MAVLink messages behind the event: a position is ``VehiclePosition``;
armed and mode changes are a ``VehicleHeartbeat`` (with MAVSDK's mode names spelled as the
pymavlink path spells PX4's: HOLD is AUTO.LOITER, RETURN_TO_LAUNCH is AUTO.RTL, ...); health
is the GPS fix and estimator readiness; a parameter read back is a ``VehicleParam``; a
command's outcome is a ``CommandAck`` under the mission's name for it; a STATUSTEXT and a loss
of offboard are ``VehicleText`` (the mode change that comes with the loss arrives as its own
heartbeat).
"""

from __future__ import annotations

from typing import Final

from bridge.backends.base import (
    ArmedEvent,
    BackendEvent,
    CommandDone,
    CommandFailed,
    HealthEvent,
    ModeEvent,
    OffboardLost,
    ParamEvent,
    PositionEvent,
    TextEvent,
)
from bridge.mission.events import (
    AckedCommand,
    CommandAck,
    Event,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehicleParam,
    VehiclePosition,
    VehicleText,
)

#: MAVSDK flight-mode names -> PX4's own names (``bridge.modes.flavor_mode_name``)
MAVSDK_MODES: Final[dict[str, str]] = {
    "READY": "AUTO.READY", "TAKEOFF": "AUTO.TAKEOFF", "HOLD": "AUTO.LOITER",
    "MISSION": "AUTO.MISSION", "RETURN_TO_LAUNCH": "AUTO.RTL", "LAND": "AUTO.LAND",
    "FOLLOW_ME": "AUTO.FOLLOW_TARGET",
}  # fmt: skip
#: backend command class names -> the mission's names for their acknowledgements
ACKED: Final[dict[str, AckedCommand]] = {
    "Arm": "arm", "Disarm": "arm", "SetMode": "mode", "Takeoff": "takeoff", "Gripper": "gripper",
    "Land": "land", "ReturnHome": "return", "MotorInterlock": "interlock",
    "RequestStreams": "streams",
}  # fmt: skip
GPS_3D_FIX = 3
WARNING = 4


class MissionEvents:
    """Keeps armed and mode together (the mission hears them as one heartbeat)."""

    def __init__(self) -> None:
        self.armed = False
        self.mode = "UNKNOWN"

    def convert(self, event: BackendEvent) -> list[Event]:
        if isinstance(event, PositionEvent):
            e = event
            return [VehiclePosition(e.lat_deg, e.lon_deg, e.alt_m,
                                    e.v_north_m_s, e.v_east_m_s, e.v_down_m_s)]  # fmt: skip
        if isinstance(event, ArmedEvent | ModeEvent):
            return [self._heartbeat(event)]
        if isinstance(event, HealthEvent):
            ok = event.global_position_ok
            return [VehicleGps(GPS_3D_FIX if ok else 0), VehicleEkf(ok and event.home_position_ok)]
        if isinstance(event, CommandDone | CommandFailed):
            return self._ack(event)
        if isinstance(event, TextEvent):
            return [VehicleText(event.text, event.severity)]
        if isinstance(event, ParamEvent):
            return [VehicleParam(event.name, event.value)]
        if isinstance(event, OffboardLost):
            return [VehicleText(f"Offboard lost: {event.reason}", WARNING)]
        return []

    def _heartbeat(self, event: ArmedEvent | ModeEvent) -> VehicleHeartbeat:
        if isinstance(event, ArmedEvent):
            self.armed = event.armed
        else:
            self.mode = MAVSDK_MODES.get(event.mode, event.mode)
        return VehicleHeartbeat(self.armed, self.mode)

    def _ack(self, event: CommandDone | CommandFailed) -> list[Event]:
        name = ACKED.get(event.command)
        if name is None:
            return []
        if isinstance(event, CommandDone):
            return [CommandAck(name, True)]
        return [CommandAck(name, False, event.reason)]
