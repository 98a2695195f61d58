"""deckhand as only the station, the router and the platform's beacon to the vehicle link (no
pilot, no mission, no endpoints), fed by the simulated platform over a real loopback link: the
rig of the beacon-to-vehicle tests, on whatever clock the test runs."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from types import TracebackType

from bridge.links import Link, make_link, parse_link_url
from bridge.rig import PLATFORM_BAUD
from bridge.station.link_spec import LinkSpec
from gcs.runtime.core import Runtime, RuntimeConfig, build_runtime
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import build_course
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.platform.world import PlatformSim
from sim_vehicle.radio import RadioConfig


async def until(cond: Callable[[], bool], max_s: float = 300.0) -> None:
    """Await a condition on the loop's clock (an AssertionError after ``max_s``)."""
    loop = asyncio.get_running_loop()
    end = loop.time() + max_s
    while not cond():
        assert loop.time() < end, f"condition not met within {max_s} s of loop time"
        await asyncio.sleep(0.05)


class BeaconRig:
    """``async with BeaconRig(speed_m_s) as rig``: the runtime started, the platform driving."""

    def __init__(self, speed_m_s: float, course: str = "line") -> None:
        config = PlatformConfig(speed_m_s=speed_m_s, gps="rtk", seed=0)
        radio = RadioConfig(baud=PLATFORM_BAUD)
        self.platform = PlatformRunner(
            [Port("gs", self._to_station, radio, "platform radio")], config, build_course(course)
        )
        links = (
            LinkSpec("platform", "udp:127.0.0.1:0", "platform"),
            LinkSpec("vehicle", "udp:127.0.0.1:0", "vehicle"),
        )
        self.runtime: Runtime = build_runtime(RuntimeConfig(links=links, beacon_to_vehicle=True))
        self._link: Link | None = None

    @property
    def sim(self) -> PlatformSim:
        return self.platform.sim

    def port(self, name: str) -> int:
        """The loopback port the station's link ``name`` listens on."""
        addr = self.runtime.station.links[name].local_address
        assert addr is not None
        return int(addr[1])

    def _to_station(self, data: bytes) -> None:
        if self._link is not None:
            self._link.send(data)

    async def __aenter__(self) -> BeaconRig:
        await self.runtime.start()
        link = make_link(parse_link_url(f"udpout:127.0.0.1:{self.port('platform')}"), name="sim")
        link.on_data = self.platform.on_data(0)
        await link.open()
        self._link = link
        self.runtime.spawn(self.platform.run(), "sim-platform")
        return self

    async def __aexit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        await self.runtime.stop_tasks()
        if self._link is not None:
            await self._link.close()
        await self.runtime.aclose()
