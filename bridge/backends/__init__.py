"""Autopilot backends behind one Protocol (``base.VehicleBackend``): commands in, events out.

``mavsdk_backend.MavsdkBackend`` is imported from its own module so that ``mavsdk`` (a native
library) is loaded only by those who use it.
"""

from __future__ import annotations

from bridge.backends.base import (
    ArmedEvent,
    BackendError,
    BackendEvent,
    CommandDone,
    CommandFailed,
    HealthEvent,
    HomeEvent,
    ModeEvent,
    OffboardLost,
    PositionEvent,
    TextEvent,
    VehicleBackend,
)

__all__ = [
    "ArmedEvent",
    "BackendError",
    "BackendEvent",
    "CommandDone",
    "CommandFailed",
    "HealthEvent",
    "HomeEvent",
    "ModeEvent",
    "OffboardLost",
    "PositionEvent",
    "TextEvent",
    "VehicleBackend",
]
