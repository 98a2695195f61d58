"""The pilot's GPS time from a synchronised station clock (``LinkTiming.station_clock_synced``).

A real station on loopback UDP, the virtual clock: STATUS frames whose fix times are 200 ms
before they are sent (by the station's wall clock in GPS time), and no helicopter at all. With
the station's clock marked synchronised the pilot estimates the 200 ms; without, it cannot.
"""

from __future__ import annotations

import asyncio
import socket

import pytest

from bridge import clock
from bridge.guidance.latency import WEEK_S, gps_time_s
from bridge.guidance.targeting import GuidanceConfig
from bridge.guidance.track import LinkTiming
from bridge.mission import MissionConfig
from bridge.pilot.pilot import Pilot
from bridge.station.station import LinkSpec, Station
from protocol import Status, encode

FIX_AGE_S = 0.2


def _estimate(synced: bool) -> tuple[bool, float]:
    """(estimated, latency flown with) after 3 s of STATUS at 5 Hz."""
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    out: dict[str, tuple[bool, float]] = {}

    async def main() -> None:
        vehicle_url = f"udpout:127.0.0.1:{sink.getsockname()[1]}"
        links = [
            LinkSpec("platform", "udp:127.0.0.1:0", "platform"),
            LinkSpec("vehicle", vehicle_url, "vehicle"),
        ]
        station = Station(links, silence_s=None)
        await station.start()
        timing = LinkTiming(platform_baud=None, fix_latency_s=0.05, station_clock_synced=synced)
        pilot = Pilot(station, MissionConfig(guidance=GuidanceConfig(timing=timing)))
        run = asyncio.create_task(pilot.run())
        addr = station.links["platform"].local_address
        assert addr is not None
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        loop = asyncio.get_running_loop()
        for seq in range(15):
            gps = gps_time_s(station.wall_time(loop.time())) - FIX_AGE_S
            tow = round((gps % WEEK_S) * 1000.0)
            status = Status(0.0, 0.0, 0.0, 0.0, 0.0, tow, 6, 18, 0.7, 0x0B, 1)
            tx.sendto(encode(status, seq), addr)
            await asyncio.sleep(0.2)  # the platform's 5 Hz
        tx.close()
        g = pilot.mission.guidance
        out["result"] = (g.latency_estimated, g.latency_s)
        await pilot.stop()
        run.cancel()
        await asyncio.gather(run, return_exceptions=True)
        await station.stop()

    try:
        clock.run(main(), speedup=None)
    finally:
        sink.close()
    return out["result"]


def test_a_synchronised_station_clock_gives_the_latency() -> None:
    estimated, latency = _estimate(synced=True)
    assert estimated and latency == pytest.approx(FIX_AGE_S, abs=0.005)


def test_an_unsynchronised_station_clock_is_not_used() -> None:
    assert _estimate(synced=False) == (False, 0.05)
