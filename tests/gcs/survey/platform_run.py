"""The simulated platform on loopback UDP beside a station, on the virtual clock."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Coroutine
from typing import Any

from bridge import clock
from bridge.links import Link, make_link, parse_link_url
from bridge.station.station import LinkSpec, Station
from protocol import Decoder, Survey
from sim_vehicle.platform import PlatformConfig
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.radio import RadioConfig


class LossyPlatform:
    """The simulated platform as the demo runs it (a UDP link to the station's), whose radio
    loses the first ``lose`` SURVEY frames sent to it; every SURVEY heard is kept."""

    def __init__(self, lose: int = 0, config: PlatformConfig | None = None) -> None:
        self.runner = PlatformRunner([Port("gs", self._send, RadioConfig(baud=57600))],
                                     config or PlatformConfig(seed=5))  # fmt: skip
        self.lose = lose
        self.heard: list[Survey] = []  # every SURVEY that reached the platform's antenna
        self._decoder = Decoder()
        self._link: Link | None = None
        self._task: asyncio.Task[None] | None = None

    @property
    def offsets(self) -> tuple[tuple[float, float], ...]:
        return tuple(self.runner.sim.geometry.survey_offsets())

    async def start(self, station: Station) -> None:
        addr = station.links["platform"].local_address
        assert addr is not None
        self._link = make_link(parse_link_url(f"udpout:127.0.0.1:{addr[1]}"), name="sim")
        self._link.on_data = self._received
        await self._link.open()
        self._task = asyncio.get_running_loop().create_task(self.runner.run())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            await asyncio.gather(self._task, return_exceptions=True)
        if self._link is not None:
            await self._link.close()

    def _send(self, data: bytes) -> None:
        if self._link is not None:
            self._link.send(data)

    def _received(self, data: bytes, now: float) -> None:
        surveys = [m for m in self._decoder.feed(data) if isinstance(m, Survey)]
        self.heard += surveys
        if surveys and self.lose > 0:
            self.lose -= 1
            return
        self.runner.received(0, data, now)


Body = Callable[[Station, LossyPlatform], Coroutine[Any, Any, None]]


def run_with_platform(body: Body, lose: int = 0, config: PlatformConfig | None = None) -> None:
    """``body(station, platform)`` on the virtual clock, both ends of the link open."""

    async def main() -> None:
        station = Station([LinkSpec("platform", "udp:127.0.0.1:0", "platform")], silence_s=None)
        platform = LossyPlatform(lose, config)
        await station.start()
        await platform.start(station)
        try:
            await body(station, platform)
        finally:
            await platform.stop()
            await station.stop()

    clock.run(main(), speedup=None)
