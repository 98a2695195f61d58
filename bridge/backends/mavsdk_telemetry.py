"""MAVSDK's telemetry streams turned into ``bridge.backends`` events (MAVSDK's values in SI).

``TelemetryPump.streams(telemetry)`` gives one coroutine per subscription (position, velocity,
heading, armed, flight mode, health, home); each converts what arrives once, keeps the latest
value the backend needs (``position``, ``home``, ``heading_deg``) and emits the event. The
telemetry object comes from ``mavsdk_backend`` (this module does not import ``mavsdk``).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Coroutine
from typing import Any

from bridge.backends.base import (
    ArmedEvent,
    BackendEvent,
    HealthEvent,
    HomeEvent,
    ModeEvent,
    PositionEvent,
    TextEvent,
)

Emit = Callable[[BackendEvent], None]
ModeHook = Callable[[ModeEvent, "str | None"], None]
POSITION_HZ = 20.0


def _now() -> float:
    return asyncio.get_running_loop().time()


class TelemetryPump:
    """Subscriptions in, events out; the latest position, home and heading kept."""

    def __init__(self, emit: Emit) -> None:
        self.emit = emit
        self.position: PositionEvent | None = None
        self.home: HomeEvent | None = None
        self.heading_deg = 0.0
        self.mode: str | None = None
        self.armed: bool | None = None
        self.on_mode: ModeHook | None = None
        self._velocity = (0.0, 0.0, 0.0)

    def streams(self, t: Any) -> list[Coroutine[Any, Any, None]]:
        return [self._rates(t), self._positions(t), self._velocities(t), self._headings(t),
                self._armed(t), self._modes(t), self._health(t), self._homes(t),
                self._texts(t)]  # fmt: skip

    async def _rates(self, t: Any) -> None:
        try:
            await t.set_rate_position(POSITION_HZ)
            await t.set_rate_velocity_ned(POSITION_HZ)
        except Exception:  # a vehicle that keeps its own rates still streams
            return

    async def _positions(self, t: Any) -> None:
        async for p in t.subscribe_position():
            vn, ve, vd = self._velocity
            self.position = PositionEvent(_now(), p.latitude_deg, p.longitude_deg,
                                          p.absolute_altitude_m, p.relative_altitude_m,
                                          vn, ve, vd)  # fmt: skip
            self.emit(self.position)

    async def _velocities(self, t: Any) -> None:
        async for v in t.subscribe_velocity_ned():
            self._velocity = (v.north_m_s, v.east_m_s, v.down_m_s)

    async def _headings(self, t: Any) -> None:
        async for h in t.subscribe_heading():
            self.heading_deg = h.heading_deg

    async def _armed(self, t: Any) -> None:
        async for armed in t.subscribe_armed():
            if armed != self.armed:
                self.armed = bool(armed)
                self.emit(ArmedEvent(_now(), self.armed))

    async def _modes(self, t: Any) -> None:
        async for mode in t.subscribe_flight_mode():
            name = str(mode.name)
            if name == self.mode:
                continue
            previous, self.mode = self.mode, name
            event = ModeEvent(_now(), name)
            self.emit(event)
            if self.on_mode is not None:
                self.on_mode(event, previous)

    async def _health(self, t: Any) -> None:
        last: tuple[bool, bool, bool] | None = None
        async for h in t.subscribe_health():
            now = (bool(h.is_global_position_ok), bool(h.is_home_position_ok), bool(h.is_armable))
            if now != last:
                last = now
                self.emit(HealthEvent(_now(), *now))

    async def _homes(self, t: Any) -> None:
        async for h in t.subscribe_home():
            home = HomeEvent(_now(), h.latitude_deg, h.longitude_deg, h.absolute_altitude_m)
            if self.home is None or (home.lat_deg, home.lon_deg, home.alt_m) != (
                self.home.lat_deg, self.home.lon_deg, self.home.alt_m
            ):  # fmt: skip
                self.home = home
                self.emit(home)

    async def _texts(self, t: Any) -> None:
        async for s in t.subscribe_status_text():
            self.emit(TextEvent(_now(), str(s.text), SEVERITY.get(str(s.type.name), 6)))


#: MAVSDK's StatusTextType names to MAVLink severities
SEVERITY = {"EMERGENCY": 0, "ALERT": 1, "CRITICAL": 2, "ERROR": 3, "WARNING": 4, "NOTICE": 5,
            "INFO": 6, "DEBUG": 7}  # fmt: skip
