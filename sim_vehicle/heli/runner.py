"""Run a SimVehicle on the event loop: physics at a fixed rate, bytes to and from links.

Physics and control step at ``physics_hz`` (250 by default) with ``bridge.clock.every``, which
catches up missed steps, so the flight is the same at any speed-up. Every ``tick_every`` steps
the vehicle's ``tick`` runs (streams, heartbeat, failsafes). Whatever the vehicle sends goes to
every link, as SITL does; what arrives on any link is fed to it. ``muted`` silences the
vehicle's transmitter (a fault for tests: the helicopter goes on flying, unheard).
"""

from __future__ import annotations

import asyncio
from collections.abc import Sequence

from bridge.clock import every
from bridge.links import Link, open_link
from sim_vehicle.heli.vehicle import SimVehicle

PHYSICS_HZ = 250.0
TICK_EVERY = 5  # 50 Hz


class HeliRunner:
    """The vehicle, its links and the fixed-rate step."""

    def __init__(
        self, vehicle: SimVehicle, physics_hz: float = PHYSICS_HZ, tick_every: int = TICK_EVERY
    ) -> None:
        self.vehicle = vehicle
        self.dt = 1.0 / physics_hz
        self.tick_every = tick_every
        self.links: list[Link] = []
        self.steps = 0
        self.muted = False

    def _received(self, data: bytes, now: float) -> None:
        self.broadcast(self.vehicle.feed(data, now))

    def broadcast(self, data: bytes) -> None:
        if data and not self.muted:
            for link in self.links:
                link.send(data)

    async def open(self, urls: Sequence[str]) -> None:
        for url in urls:
            self.links.append(await open_link(url, name=f"mavlink {url}", on_data=self._received))

    async def close(self) -> None:
        for link in self.links:
            await link.close()
        self.links.clear()

    def step(self, now: float) -> None:
        v = self.vehicle
        v.step(now, self.dt)
        self.steps += 1
        if self.steps % self.tick_every == 0:
            self.broadcast(v.tick(now))

    async def run(self, duration_s: float | None = None) -> None:
        """Step until cancelled, or for ``duration_s`` of loop time."""
        task = asyncio.ensure_future(every(self.dt, self.step))
        try:
            if duration_s is None:
                await task
            else:
                await asyncio.sleep(duration_s)
        finally:
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)
