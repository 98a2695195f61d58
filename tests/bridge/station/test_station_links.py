"""The station across drops: a TCP peer that goes and comes back, a serial device unplugged,
and a whole 20 Hz run on the virtual clock."""

from __future__ import annotations

import asyncio
import os
from pathlib import Path

from link_helpers import FAST, Pty, wait_for
from mav_helpers import targets

from bridge.clock import run
from bridge.links import Backoff, open_link
from bridge.station.station import LinkEvent, LinkSpec, PlatformMessage, Station
from protocol import encode


async def test_tcp_platform_drop_is_a_gap_of_link_events() -> None:
    station = Station([LinkSpec("platform", "tcpin:127.0.0.1:0", "platform")])
    sub = station.subscribe("rec", kinds=[PlatformMessage, LinkEvent])
    seen: list[object] = []

    def peer_gone() -> bool:
        seen.extend(sub.drain())
        return any(isinstance(e, LinkEvent) and e.kind == "peer_down" for e in seen)

    async with station:
        addr = station.links["platform"].local_address
        assert addr is not None
        # The platform is a TCP client of the station; it sends, vanishes mid-message, returns.
        _, w = await asyncio.open_connection(*addr)
        w.write(encode(targets(0), 0) + encode(targets(1), 1)[:30])
        await w.drain()
        await wait_for(lambda: station.link_stats("platform").messages == 1)
        w.close()
        await wait_for(peer_gone)
        _, w = await asyncio.open_connection(*addr)
        w.write(encode(targets(5), 5))
        await w.drain()
        await wait_for(lambda: station.link_stats("platform").messages == 2)
        w.close()
    events = seen + sub.drain()
    seqs = [e.msg.seq for e in events if isinstance(e, PlatformMessage)]
    kinds = [e.kind for e in events if isinstance(e, LinkEvent)]
    assert seqs == [0, 5]
    assert kinds[:4] == ["up", "peer_up", "peer_down", "peer_up"]
    snap = station.link_stats("platform")
    assert snap.lost == 4  # 1..4 never arrived whole
    assert snap.crc_errors == 0  # the cut message ended with its client's stream


async def test_tcp_client_station_reconnects_and_decodes_after(tmp_path: Path) -> None:
    frames: asyncio.Queue[bytes] = asyncio.Queue()

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        writer.write(await frames.get())
        await writer.drain()
        writer.close()  # the peer drops after each burst

    server = await asyncio.start_server(serve, "127.0.0.1", 0, reuse_address=True)
    port = server.sockets[0].getsockname()[1]
    station = Station([LinkSpec("p", f"tcp:127.0.0.1:{port}", "platform")], backoff=FAST)
    sub = station.subscribe("rec", kinds=[LinkEvent])
    try:
        async with station:
            frames.put_nowait(encode(targets(0), 0) + encode(targets(1), 1)[:20])
            await wait_for(lambda: station.link_stats("p").messages == 1)
            await wait_for(lambda: not station.links["p"].is_up)
            frames.put_nowait(encode(targets(2), 2))
            await wait_for(lambda: station.link_stats("p").messages == 2)
            kinds = [e.kind for e in sub.drain() if isinstance(e, LinkEvent)]
            assert kinds[:3] == ["up", "down", "reconnecting"] and kinds.count("up") >= 2
            decoder = station.decoder("p")
            assert decoder is not None and decoder.stats.truncated == 1
            assert station.link_stats("p").crc_errors == 0  # the cut message did not poison
    finally:
        server.close()
        await server.wait_closed()


async def test_serial_platform_survives_unplugging(tmp_path: Path) -> None:
    first = Pty()
    path = tmp_path / "ttyPLATFORM"
    path.symlink_to(first.path)
    station = Station(
        [LinkSpec("platform", f"serial:{path}:57600", "platform")],
        backoff=FAST,
        serial_watch_s=0.05,
    )
    sub = station.subscribe("rec", kinds=[LinkEvent])
    second: Pty | None = None
    try:
        async with station:
            assert station.links["platform"].transmission_time_s(57) == 57 * 10 / 57600
            os.write(first.master, encode(targets(0), 0))
            await wait_for(lambda: station.link_stats("platform").messages == 1)
            path.unlink()
            first.close()
            await wait_for(lambda: not station.links["platform"].is_up)
            second = Pty()
            path.symlink_to(second.path)
            await wait_for(lambda: station.links["platform"].is_up)
            os.write(second.master, encode(targets(1), 1))
            await wait_for(lambda: station.link_stats("platform").messages == 2)
        kinds = [e.kind for e in sub.drain() if isinstance(e, LinkEvent)]
        assert kinds[0] == "up" and kinds[1] == "down" and "reconnecting" in kinds
        assert kinds.count("up") == 2 and kinds[-1] == "down"  # the last: closed at stop
    finally:
        first.close()
        if second is not None:
            second.close()


def test_a_minute_at_20_hz_on_the_virtual_clock() -> None:
    async def main() -> tuple[dict[str, float], int, float]:
        station = Station([LinkSpec("platform", "memory:virtual", "platform")])
        sub = station.subscribe("rec", maxsize=100_000, kinds=[PlatformMessage])
        async with station:
            tx = await open_link("memory:virtual", backoff=Backoff())
            loop = asyncio.get_running_loop()
            start = loop.time()
            for seq in range(1200):
                await asyncio.sleep(max(0.0, start + seq * 0.05 - loop.time()))
                tx.send(encode(targets(seq % 256), seq % 256))
            await asyncio.sleep(0.01)
            snap = station.link_stats("platform")
            await tx.close()
        stamps = [e.t for e in sub.drain()]
        return snap.rates_hz, len(stamps), stamps[-1] - stamps[0]

    rates, n, span = run(main(), speedup=None)
    assert n == 1200
    assert abs(span - 59.95) < 1e-6  # the stamps are loop time, exact on the virtual clock
    assert abs(rates["TARGETS"] - 20.0) < 0.5


def test_a_pause_on_a_connectionless_link_is_a_silent_then_active_gap() -> None:
    async def main() -> list[LinkEvent]:
        station = Station([LinkSpec("platform", "memory:pause", "platform")], silence_s=2.0)
        sub = station.subscribe("rec", kinds=[LinkEvent])
        async with station:
            tx = await open_link("memory:pause")
            loop = asyncio.get_running_loop()
            start = loop.time()
            schedule = [k * 0.05 for k in range(60)] + [8.0 + k * 0.05 for k in range(60)]
            for seq, at in enumerate(schedule):
                await asyncio.sleep(max(0.0, start + at - loop.time()))
                tx.send(encode(targets(seq), seq))
            await asyncio.sleep(0.01)
            await tx.close()
        return [e for e in sub.drain() if isinstance(e, LinkEvent)]

    events = run(main(), speedup=None)
    gap = [e for e in events if e.kind in ("silent", "active")]
    assert [e.kind for e in gap] == ["silent", "active"]
    silent, active = gap
    assert 2.95 + 2.0 <= silent.t <= 2.95 + 2.6  # noticed within a check period
    assert active.detail == "data again after 5.0 s"
