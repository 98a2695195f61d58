"""The platform as a MAVLink vehicle of its own, for the router's endpoints.

ArduPilot's ship-landing set-up makes the deck a vehicle (a Rover board sending
GLOBAL_POSITION_INT under its own system id, 17 in its documentation) so that ground stations
draw it and FOLLOW can follow it (``FOLL_SYSID``). ``PlatformBeacon(station, platform_link,
router, system_id=17)`` does that from the platform link: a HEARTBEAT (MAV_TYPE_GROUND_ROVER,
no autopilot) every second, and on every TARGETS frame a GLOBAL_POSITION_INT at the antenna:
the last STATUS fix carried forward by the frame's velocity to the frame's arrival, with its
velocity and heading, and as ``relative_alt`` its height above its first fix (the platform's
home, as a Rover board reports it; ArduPilot FOLLOW uses it with FOLL_ALT_TYPE 1, its
default). ``to_vehicle=True`` sends them to the vehicle as well (the beacon FOLLOW uses).
Everything goes out through the router (``Router.originate``), to every endpoint by its
filter.

The bucket points and the two areas (``bridge.router.platform_plan``): once a second of the
platform's frames, NAMED_VALUE_FLOAT offsets of each point and area centre from the antenna,
to every endpoint (not to the vehicle); and a fence (the areas) and a rally set (the points)
for whoever downloads them: the router gives the beacon what endpoints address to its system
(``Router.serve``), and the answers go back to the asker only (addressed to it).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.pilot.mavlink_side import pack_next
from bridge.router.endpoint import PLATFORM_SYSID
from bridge.router.platform_plan import PlanServer, named_values
from bridge.router.router import Router
from bridge.station.events import PlatformMessage
from bridge.station.station import Station
from protocol import Status, Targets
from protocol.geodesy import flat_earth_point

M = mavlink
HEARTBEAT_S = 1.0
NAMED_VALUE_S = 1.0  # of the platform's frames' time


class PlatformBeacon:
    """HEARTBEAT and GLOBAL_POSITION_INT of the platform under its own system id."""

    def __init__(
        self,
        station: Station,
        platform_link: str,
        router: Router,
        *,
        system_id: int = PLATFORM_SYSID,
        to_vehicle: bool = False,
    ) -> None:
        self.station = station
        self.router = router
        self.to_vehicle = to_vehicle
        self.mav = M.MAVLink(None, system_id, 1)
        self._fix: tuple[Status, float] | None = None  # the last STATUS and its arrival
        self._sub = station.subscribe(
            "beacon", maxsize=256, kinds=[PlatformMessage], links=[platform_link]
        )
        self._t0: float | None = None
        self._home_alt_m: float | None = None  # the first fix's: relative_alt's zero
        self._targets: Targets | None = None  # the last TARGETS
        self._named_t = float("-inf")
        self.plans = PlanServer(self.mav)
        router.serve(system_id, self.request)

    async def run(self) -> None:
        """Heartbeats on the loop's clock and a position per TARGETS, until the station stops."""
        beat = asyncio.get_running_loop().create_task(self._beat(), name="beacon-heartbeat")
        try:
            while True:
                try:
                    first = await self._sub.get()
                except StopAsyncIteration:
                    return
                for event in (first, *self._sub.drain()):
                    if isinstance(event, PlatformMessage):
                        self.take(event.msg, event.t)
        finally:
            beat.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await beat

    async def _beat(self) -> None:
        while True:
            self._send(self.mav.heartbeat_encode(
                M.MAV_TYPE_GROUND_ROVER, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE
            ), self.station.now())  # fmt: skip
            await asyncio.sleep(HEARTBEAT_S)

    def take(self, msg: object, t: float) -> None:
        """One platform message: a STATUS is the fix, a TARGETS the moment to send it."""
        if isinstance(msg, Status):
            self._fix = (msg, t)
        elif isinstance(msg, Targets) and self._fix is not None:
            self._targets = msg
            position = self.position(msg, t)
            self._send(position, t)
            if t - self._named_t >= NAMED_VALUE_S:
                self._named_t = t
                self._named(msg, position, t)

    def request(self, msg: Any, t: float) -> None:
        """A message an endpoint addressed to the platform: the plans' download answered."""
        alt_m = self._fix[0].antenna_alt_m if self._fix is not None else 0.0
        for reply in self.plans.answer(msg, self._targets, alt_m):
            pack_next(reply, self.mav)
            self.router.originate(reply, t)

    def _named(self, targets: Targets, position: Any, t: float) -> None:
        antenna = (position.lat / 1e7, position.lon / 1e7)
        for name, value in named_values(targets, antenna):
            msg = self.mav.named_value_float_encode(position.time_boot_ms, name.encode(), value)
            pack_next(msg, self.mav)
            self.router.originate(msg, t)

    def position(self, targets: Targets, t: float) -> Any:
        """GLOBAL_POSITION_INT of the antenna at ``t``: the fix carried by the velocity."""
        assert self._fix is not None
        status, fix_t = self._fix
        dt = max(0.0, t - fix_t)
        lat, lon = flat_earth_point(
            status.antenna_lat_deg, status.antenna_lon_deg,
            targets.v_north_m_s * dt, targets.v_east_m_s * dt,
        )  # fmt: skip
        if self._t0 is None:
            self._t0 = t
        if self._home_alt_m is None:
            self._home_alt_m = status.antenna_alt_m
        relative_mm = round((status.antenna_alt_m - self._home_alt_m) * 1000)
        heading = round(targets.heading_deg % 360.0 * 100) % 36000
        return self.mav.global_position_int_encode(
            int((t - self._t0) * 1000) & 0xFFFFFFFF, round(lat * 1e7), round(lon * 1e7),
            round(status.antenna_alt_m * 1000), relative_mm,
            _cm_s(targets.v_north_m_s), _cm_s(targets.v_east_m_s), 0, heading,
        )  # fmt: skip

    def _send(self, msg: Any, t: float) -> None:
        pack_next(msg, self.mav)
        self.router.originate(msg, t, to_vehicle=self.to_vehicle)


def _cm_s(v_m_s: float) -> int:
    """A velocity in cm/s, clamped to the int16 field."""
    return max(-32767, min(32767, round(v_m_s * 100))) if math.isfinite(v_m_s) else 0
