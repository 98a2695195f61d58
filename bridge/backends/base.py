"""The seam between the mission and an autopilot library: commands in, events out.

A backend connects to one vehicle, carries out the mission's typed commands
(``bridge.mission.commands``: Arm, Disarm, Takeoff, SetMode, SendSetPoint, Land, ReturnHome,
Gripper, ...) and reports what the vehicle does as typed events on one async iterator. The
pymavlink path (``bridge.pilot.mavlink_side`` on a Station's vehicle link) and the MAVSDK
path (``bridge.backends.mavsdk_backend``) both fit it, so one mission runs on either::

    backend = MavsdkBackend()
    await backend.connect("udpin://0.0.0.0:14540")
    async for event in backend.events():        # PositionEvent, ArmedEvent, ModeEvent, ...
        for command in mission.step(events_from(event), now):
            await backend.execute(command)

``execute`` never raises for the vehicle's refusal: a refused or failed command comes back as
a ``CommandFailed`` event with a one-line reason, so the mission's failsafes decide.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Protocol

from bridge.mission.commands import Command


@dataclass(frozen=True, slots=True)
class PositionEvent:
    """Where the vehicle is: WGS-84, altitude above mean sea level and above home, velocity."""

    time_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    rel_alt_m: float
    v_north_m_s: float = 0.0
    v_east_m_s: float = 0.0
    v_down_m_s: float = 0.0


@dataclass(frozen=True, slots=True)
class ArmedEvent:
    time_s: float
    armed: bool


@dataclass(frozen=True, slots=True)
class ModeEvent:
    """The flight mode by the library's name (MAVSDK's: HOLD, OFFBOARD, LAND, ...)."""

    time_s: float
    mode: str


@dataclass(frozen=True, slots=True)
class HealthEvent:
    time_s: float
    global_position_ok: bool
    home_position_ok: bool
    armable: bool


@dataclass(frozen=True, slots=True)
class HomeEvent:
    time_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass(frozen=True, slots=True)
class TextEvent:
    """A STATUSTEXT from the vehicle (the gripper's outcome comes this way); severity 0-7."""

    time_s: float
    text: str
    severity: int = 6


@dataclass(frozen=True, slots=True)
class ParamEvent:
    """A parameter's value as the vehicle reported it (read back after a ``WriteParam``)."""

    time_s: float
    name: str
    value: float


@dataclass(frozen=True, slots=True)
class OffboardLost:
    """Offboard control ended without our asking: the mode left OFFBOARD, or set-points stopped."""

    time_s: float
    reason: str


@dataclass(frozen=True, slots=True)
class CommandFailed:
    """A command the vehicle refused or that could not be carried out; ``reason`` is one line."""

    time_s: float
    command: str
    reason: str


@dataclass(frozen=True, slots=True)
class CommandDone:
    time_s: float
    command: str


BackendEvent = (
    PositionEvent
    | ArmedEvent
    | ModeEvent
    | HealthEvent
    | HomeEvent
    | TextEvent
    | ParamEvent
    | OffboardLost
    | CommandFailed
    | CommandDone
)


NO_SIGNING = (
    "MAVSDK's Python binding offers no MAVLink signing: use the pymavlink backend with "
    "--signing-key, or let MAVProxy sign the radio link (docs/guidance.md)"
)


class BackendError(RuntimeError):
    """The backend cannot reach the vehicle at all (bad URL, no autopilot): one line."""


class VehicleBackend(Protocol):
    """What the pilot needs from an autopilot library."""

    name: str

    async def connect(self, url: str, timeout_s: float = 20.0) -> None:
        """Open ``url`` and wait for the autopilot; ``BackendError`` when it cannot."""
        ...

    async def execute(self, command: Command) -> None:
        """Carry out one mission command; refusals come back as ``CommandFailed`` events."""
        ...

    def events(self) -> AsyncIterator[BackendEvent]:
        """Everything the vehicle reports, in order, until ``close``."""
        ...

    async def close(self) -> None: ...
