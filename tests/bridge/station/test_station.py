"""The station fed by real links: decoding, stamps, fan-out, bounded queues, boot text."""

from __future__ import annotations

import asyncio
import socket
import struct
import time

import pytest
from link_helpers import FAST, wait_for
from mav_helpers import Sender, targets

from bridge.links import LinkOpenError
from bridge.modes import mode_name
from bridge.station.station import (
    LinkEvent,
    LinkSpec,
    PlatformMessage,
    RawChunk,
    Station,
    VehicleMessage,
)
from protocol import encode
from protocol.crc import CRC16


def udp_sender() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    return s


async def test_platform_bytes_arrive_decoded_and_stamped() -> None:
    station = Station([LinkSpec("platform", "udp:127.0.0.1:0", "platform")])
    async with station:
        sub = station.subscribe("t", kinds=[RawChunk, PlatformMessage])
        addr = station.links["platform"].local_address
        assert addr is not None
        tx = udp_sender()
        sent = [targets(seq) for seq in range(3)]
        loop = asyncio.get_running_loop()
        before = loop.time()
        wire = b"".join(encode(m, m.seq) for m in sent)
        tx.sendto(wire[:80], addr)  # one message and a bit
        tx.sendto(wire[80:], addr)
        events: list[object] = []
        while sum(isinstance(e, PlatformMessage) for e in events) < 3:
            events.append(await asyncio.wait_for(sub.get(), 10))
        tx.close()
        chunks = [e for e in events if isinstance(e, RawChunk)]
        msgs = [e for e in events if isinstance(e, PlatformMessage)]
        assert [m.msg for m in msgs] == sent
        assert b"".join(c.data for c in chunks) == wire
        # each message carries the stamp of the chunk that completed it
        assert msgs[0].t == chunks[0].t and msgs[1].t == msgs[2].t == chunks[1].t
        assert before <= chunks[0].t <= chunks[1].t <= loop.time()
        assert abs(station.wall_time(chunks[0].t) - time.time()) < 60
    assert sub.closed


def forged_targets(seq: int, lat1: float) -> bytes:
    """A TARGETS frame whose lat1 is replaced, with a CRC that is valid again."""
    body = bytearray(encode(targets(seq), seq)[2:-2])
    body[3:11] = struct.pack("<d", lat1)
    return b"\xeb\x90" + bytes(body) + struct.pack("<H", CRC16(bytes(body)))


async def test_platform_values_refused_are_counted_and_told_not_published() -> None:
    station = Station([LinkSpec("platform", "udp:127.0.0.1:0", "platform")])
    async with station:
        sub = station.subscribe("t", kinds=[RawChunk, PlatformMessage, LinkEvent])
        addr = station.links["platform"].local_address
        assert addr is not None
        tx = udp_sender()
        wire = [encode(targets(0), 0), forged_targets(1, float("inf")), forged_targets(2, 91.0)]
        wire.append(encode(targets(3), 3))
        for frame in wire:
            tx.sendto(frame, addr)
        events: list[object] = []
        while sum(isinstance(e, PlatformMessage) for e in events) < 2:
            events.append(await asyncio.wait_for(sub.get(), 10))
        tx.close()
        assert [e.msg.seq for e in events if isinstance(e, PlatformMessage)] == [0, 3]
        refused = [e for e in events if isinstance(e, LinkEvent) and e.kind == "invalid"]
        # Within a second of the first, the second refusal is counted but not told again.
        assert [(e.link, e.detail) for e in refused] == [
            ("platform", "TARGETS seq 1: points[1].lat is inf (not finite)"),
        ]
        assert b"".join(e.data for e in events if isinstance(e, RawChunk)) == b"".join(wire)
        snap = station.link_stats("platform")
        assert snap.invalid_values == 2 and snap.messages == 2 and snap.lost == 0
        assert "invalid 2" in snap.line()


async def test_a_flood_of_refused_frames_is_counted_in_full_and_told_once_a_second() -> None:
    station = Station([LinkSpec("platform", "memory:flood", "platform")])
    async with station:
        sub = station.subscribe("t", kinds=[LinkEvent])
        t0 = station.now()
        for i in range(300):  # 150 Hz of forged frames for two seconds
            station.feed("platform", forged_targets(i & 0xFF, float("nan")), t0 + i / 150)
        told = [e for e in sub.drain() if e.kind == "invalid"]
        assert station.link_stats("platform").invalid_values == 300
        assert [round(e.t - t0, 2) for e in told] == [0.0, 1.0, 2.0][: len(told)]
        assert len(told) == 2
        assert told[0].detail == "TARGETS seq 0: points[1].lat is nan (not finite)"
        assert told[1].detail.endswith("(and 149 more refused since the last)")


async def test_mavlink_bytes_arrive_as_vehicle_messages() -> None:
    station = Station([LinkSpec("heli", "udp:127.0.0.1:0", "vehicle")])
    async with station:
        sub = station.subscribe("t", kinds=[VehicleMessage])
        addr = station.links["heli"].local_address
        assert addr is not None
        tx = udp_sender()
        heli = Sender(1, 1)
        tx.sendto(heli.heartbeat(custom_mode=4, armed=True), addr)
        tx.sendto(heli.position(32.0, 118.0, 10.0), addr)
        first = await asyncio.wait_for(sub.get(), 10)
        second = await asyncio.wait_for(sub.get(), 10)
        assert isinstance(first, VehicleMessage) and isinstance(second, VehicleMessage)
        assert (first.type, first.system, first.component) == ("HEARTBEAT", 1, 1)
        assert second.type == "GLOBAL_POSITION_INT" and second.msg.relative_alt == 10000
        state = station.vehicle().snapshot(second.t)
        assert state.mode == "GUIDED" and state.armed
        assert state.position is not None and state.position.alt_rel_m == pytest.approx(10.0)
        # replies go back to the vehicle (the pinned peer: the first heard from)
        assert station.send("heli", Sender(255, 190).heartbeat())
        data, _ = tx.recvfrom(1024)
        assert data[0] == 0xFD
        tx.close()


async def test_slow_consumer_drops_are_counted_and_do_not_stall_others() -> None:
    station = Station([LinkSpec("platform", "memory:slow", "platform")], backoff=FAST)
    async with station:
        slow = station.subscribe("slow", maxsize=5, kinds=[PlatformMessage])
        fast = station.subscribe("fast", maxsize=10, kinds=[PlatformMessage])
        newest = station.subscribe("newest", maxsize=5, kinds=[PlatformMessage], drop="newest")
        got: list[int] = []

        async def consume() -> None:
            async for ev in fast:
                assert isinstance(ev, PlatformMessage)
                got.append(ev.msg.seq)

        task = asyncio.create_task(consume())
        for seq in range(200):
            station.feed("platform", encode(targets(seq), seq))
            await asyncio.sleep(0)  # the fast consumer keeps up, the slow one never reads
        await wait_for(lambda: len(got) == 200)
        assert got == list(range(200))
        assert slow.dropped == 195 and slow.qsize == 5
        kept = [e.msg.seq for e in slow.drain() if isinstance(e, PlatformMessage)]
        assert kept == [195, 196, 197, 198, 199]  # the oldest were dropped
        kept = [e.msg.seq for e in newest.drain() if isinstance(e, PlatformMessage)]
        assert kept == [0, 1, 2, 3, 4] and newest.dropped == 195
        assert fast.dropped == 0
    await asyncio.wait_for(task, 10)  # the station's stop ends the iteration


async def test_boot_text_before_mavlink_on_tcp_is_skipped() -> None:
    heli = Sender(1, 1)
    boot = b"U-Boot 2016.03\r\nbooting ArduPilot...\r\nInit ArduCopter V4.5.0 heli\r\n"
    frames = heli.heartbeat(custom_mode=0) + heli.heartbeat(custom_mode=5)

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        writer.write(boot + frames[:7])
        await writer.drain()
        await asyncio.sleep(0.01)
        writer.write(frames[7:])
        await writer.drain()

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    station = Station([LinkSpec("heli", f"tcp:127.0.0.1:{port}", "vehicle")], backoff=FAST)
    try:
        sub = station.subscribe("t", kinds=[VehicleMessage])
        async with station:
            modes = []
            for _ in range(2):
                ev = await asyncio.wait_for(sub.get(), 10)
                assert isinstance(ev, VehicleMessage)
                modes.append(mode_name(ev.msg.autopilot, ev.msg.base_mode, ev.msg.custom_mode))
            assert modes == ["STABILIZE", "LOITER"]
            assert station.vehicle().snapshot(ev.t).mode == "LOITER"
            stats = station.link_stats("heli")
            assert stats.bytes_discarded == len(boot)
            assert stats.crc_errors == 0 and stats.messages == 2 and stats.lost == 0
    finally:
        server.close()
        await server.wait_closed()


async def test_link_events_reach_subscribers_and_a_bad_link_fails_start() -> None:
    holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    holder.bind(("127.0.0.1", 0))
    port = holder.getsockname()[1]
    station = Station(
        [
            LinkSpec("ok", "udp:127.0.0.1:0", "raw"),
            LinkSpec("busy", f"udp:127.0.0.1:{port}", "platform"),
        ]
    )
    sub = station.subscribe("events", kinds=[LinkEvent])
    with pytest.raises(LinkOpenError, match="busy"):
        await station.start()
    holder.close()
    assert not station.links["ok"].is_up
    kinds = [(e.link, e.kind) for e in sub.drain() if isinstance(e, LinkEvent)]
    assert kinds == [("ok", "up"), ("ok", "down")]


async def test_duplicate_names_and_bad_roles_are_refused() -> None:
    station = Station([LinkSpec("a", "udp::0", "raw")])
    with pytest.raises(ValueError, match="duplicate"):
        station.add_link(LinkSpec("a", "udp::0", "raw"))
    with pytest.raises(ValueError, match="role"):
        station.add_link(LinkSpec("b", "udp::0", "bogus"))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="event type"):
        station.subscribe("x", kinds=[int])


async def test_a_real_mavutil_client_on_a_udp_vehicle_link() -> None:
    from pymavlink import mavutil

    station = Station([LinkSpec("heli", "udp:127.0.0.1:0", "vehicle")])
    sub = station.subscribe("t", kinds=[VehicleMessage])
    async with station:
        addr = station.links["heli"].local_address
        assert addr is not None
        conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{addr[1]}",
            source_system=1,
            source_component=1,
            dialect="ardupilotmega",
        )
        try:
            conn.mav.heartbeat_send(
                mavutil.mavlink.MAV_TYPE_HELICOPTER,
                mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                6,
                mavutil.mavlink.MAV_STATE_STANDBY,
            )
            ev = await asyncio.wait_for(sub.get(), 10)
            assert isinstance(ev, VehicleMessage) and ev.type == "HEARTBEAT"
            assert station.vehicle().snapshot(ev.t).mode == "RTL"
            # and the client hears the station's reply on its own socket
            assert station.send("heli", Sender(255, 190).heartbeat())
            loop = asyncio.get_running_loop()
            deadline = loop.time() + 10
            reply = None
            while reply is None and loop.time() < deadline:
                reply = conn.recv_match(type="HEARTBEAT", blocking=False)
                await asyncio.sleep(0.005)
            assert reply is not None and reply.get_srcSystem() == 255
        finally:
            conn.close()
