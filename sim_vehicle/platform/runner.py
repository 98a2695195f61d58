"""Runs a simulated platform on the event loop's clock and puts its frames on links.

The physics steps with ``bridge.clock.every`` at the fixed physics rate. Each frame the
controller sends goes through the link's downlink ``Radio`` and is handed to the link's
``send`` at its delivery time; bytes received from a link go through its uplink ``Radio`` and
are fed to the controller when they have arrived, and any ACK goes back the same way. A link is
anything with ``send(bytes)`` (a ``bridge.links.Link``, or a list's append in a test).
"""

from __future__ import annotations

import asyncio
import contextlib
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from bridge.clock import every
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.controller import OutFrame, Role
from sim_vehicle.platform.courses import Course
from sim_vehicle.platform.survey_script import SurveyScript
from sim_vehicle.platform.world import PlatformSim
from sim_vehicle.radio import Radio, RadioConfig

SendFn = Callable[[bytes], object]


@dataclass(slots=True)
class Port:
    """One link of the platform: its role, how to send on it, and its two radio directions."""

    role: Role
    send: SendFn
    radio: RadioConfig = field(default_factory=RadioConfig)
    name: str = ""
    frames_sent: int = 0


class PlatformRunner:
    """A ``PlatformSim`` wired to its ports, stepped on the running loop's clock."""

    def __init__(
        self,
        ports: Sequence[Port],
        config: PlatformConfig | None = None,
        course: Course | None = None,
        *,
        survey_script: SurveyScript | None = None,
    ) -> None:
        self.config = config or PlatformConfig()
        self.ports = tuple(ports)
        roles = tuple(p.role for p in self.ports)
        self.sim = PlatformSim(self.config, course, roles)
        self.survey_script = survey_script
        # Each direction of each link draws from its own generator, all seeded from the run's.
        seeds = random.Random(self.config.seed ^ 0x5EED)
        self.downlinks = [Radio(p.radio, random.Random(seeds.getrandbits(64))) for p in ports]
        self.uplinks = [Radio(p.radio, random.Random(seeds.getrandbits(64))) for p in ports]
        self._loop: asyncio.AbstractEventLoop | None = None

    # --- the two directions --------------------------------------------------------------------

    def _emit(self, frames: list[OutFrame]) -> None:
        loop = self._loop
        assert loop is not None
        for f in frames:
            delivery = self.downlinks[f.link].send(f.data, f.time_s)
            if delivery is not None:
                loop.call_at(delivery[0], self._deliver, f.link, delivery[1])

    def _deliver(self, link: int, data: bytes) -> None:
        port = self.ports[link]
        port.frames_sent += 1
        port.send(data)

    def received(self, link: int, data: bytes, now: float | None = None) -> None:
        """Bytes that arrived from link ``link`` (a Link's ``on_data`` calls this)."""
        loop = self._loop or asyncio.get_running_loop()
        self._loop = loop
        t = loop.time() if now is None else now
        delivery = self.uplinks[link].send(bytes(data), t)
        if delivery is not None:
            loop.call_at(delivery[0], self._feed, link, delivery[1])

    def on_data(self, link: int) -> Callable[[bytes, float], None]:
        """A ``bridge.links`` data callback for link ``link``."""
        return lambda data, now: self.received(link, data, now)

    def _feed(self, link: int, data: bytes) -> None:
        assert self._loop is not None
        self._emit(self.sim.controller.feed(link, data, self._loop.time()))

    # --- stepping --------------------------------------------------------------------------

    def step(self, now: float) -> None:
        """One physics step at loop time ``now``."""
        script = self.survey_script
        if script is not None:
            script.update(self.sim, self.sim.time_s)
        frames = self.sim.step(now)
        if frames:
            self._emit(frames)

    async def run(self, duration_s: float | None = None) -> None:
        """Step until ``duration_s`` of loop time has passed (forever with None)."""
        self._loop = asyncio.get_running_loop()
        task = asyncio.ensure_future(every(self.sim.dt_s, self.step))
        try:
            done, _ = await asyncio.wait([task], timeout=duration_s)
            if task in done:
                task.result()  # a step's exception ends the run with it
        finally:
            if not task.done():
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
