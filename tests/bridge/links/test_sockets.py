"""UDP listen, udpout, TCP client and server over real loopback sockets."""

from __future__ import annotations

import asyncio
import socket

import pytest
from link_helpers import FAST, Recorder, wait_for

from bridge.links import LinkOpenError, open_link


async def test_udp_listen_receives_stamps_and_replies_to_the_first_peer(
    recorder: Recorder,
) -> None:
    link = await open_link(
        "udp:127.0.0.1:0", name="p", on_data=recorder.data, on_event=recorder.event
    )
    try:
        assert link.is_up and link.baud is None and link.transmission_time_s(57) == 0.0
        addr = link.local_address
        assert addr is not None and addr[1] > 0
        assert not link.send(b"nobody yet")  # no peer heard from
        peers = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
        for s in peers:
            s.bind(("127.0.0.1", 0))
            s.setblocking(False)
        loop = asyncio.get_running_loop()
        before = loop.time()
        peers[0].sendto(b"one", addr)
        await wait_for(lambda: recorder.received == b"one")
        peers[1].sendto(b"two", addr)  # not the pinned peer: dropped
        await wait_for(lambda: link.counters.foreign == 1)
        assert recorder.received == b"one"
        assert all(before <= t <= loop.time() for _, t in recorder.chunks)
        assert link.send(b"reply")
        data = await loop.sock_recv(peers[0], 100)
        assert data == b"reply"
        assert link.counters.bytes_in == 3 and link.counters.bytes_out == 5
        assert recorder.kinds()[:3] == ["up", "peer_up", "foreign"]
        for s in peers:
            s.close()
    finally:
        await link.close()
    assert recorder.kinds()[-1] == "down"


async def test_udpout_sends_and_hears_replies(recorder: Recorder) -> None:
    server = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    server.bind(("127.0.0.1", 0))
    server.setblocking(False)
    port = server.getsockname()[1]
    link = await open_link(f"udpout:127.0.0.1:{port}", on_data=recorder.data)
    try:
        loop = asyncio.get_running_loop()
        assert link.send(b"hello")
        data, addr = await asyncio.wait_for(loop.sock_recvfrom(server, 100), 10)
        assert data == b"hello"
        server.sendto(b"back", addr)
        await wait_for(lambda: recorder.received == b"back")
    finally:
        await link.close()
        server.close()


async def test_udpout_to_nobody_stays_up() -> None:
    free = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    free.bind(("127.0.0.1", 0))
    port = free.getsockname()[1]
    free.close()
    link = await open_link(f"udpout:127.0.0.1:{port}")
    try:
        for _ in range(5):
            assert link.send(b"x")
            await asyncio.sleep(0)
        assert link.is_up
    finally:
        await link.close()


async def test_tcp_server_serves_one_client_and_takes_it_back(recorder: Recorder) -> None:
    link = await open_link("tcpin:127.0.0.1:0", on_data=recorder.data, on_event=recorder.event)
    try:
        addr = link.local_address
        assert addr is not None
        first = await asyncio.open_connection(*addr)
        await wait_for(lambda: recorder.kinds().count("peer_up") == 1)
        second = await asyncio.open_connection(*addr)
        assert await second[0].read() == b""  # refused: closed at once
        assert link.counters.foreign == 1 and recorder.kinds().count("foreign") == 1
        first[1].write(b"a")
        await first[1].drain()
        await wait_for(lambda: recorder.received == b"a")
        assert link.send(b"all")
        assert await first[0].readexactly(3) == b"all"
        first[1].close()
        await wait_for(lambda: "peer_down" in recorder.kinds())
        assert link.is_up and not link.send(b"nobody")
        again = await asyncio.open_connection(*addr)  # the pin is free again
        await wait_for(lambda: recorder.kinds().count("peer_up") == 2)
        again[1].write(b"b")
        await again[1].drain()
        await wait_for(lambda: recorder.received == b"ab")
        assert link.send(b"left")
        assert await again[0].readexactly(4) == b"left"
        again[1].close()
        second[1].close()
    finally:
        await link.close()


async def test_tcp_client_sends_and_receives(recorder: Recorder) -> None:
    got: asyncio.Queue[bytes] = asyncio.Queue()

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        got.put_nowait(await reader.readexactly(4))
        writer.write(b"pong")
        await writer.drain()

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    link = await open_link(f"tcp:127.0.0.1:{port}", on_data=recorder.data, backoff=FAST)
    try:
        assert link.is_up and link.send(b"ping")
        assert await asyncio.wait_for(got.get(), 10) == b"ping"
        await wait_for(lambda: recorder.received == b"pong")
    finally:
        await link.close()
        server.close()
        await server.wait_closed()


@pytest.mark.parametrize("kind", ["udp", "tcpin"])
async def test_port_in_use_is_a_one_line_open_error(kind: str) -> None:
    stype = socket.SOCK_DGRAM if kind == "udp" else socket.SOCK_STREAM
    holder = socket.socket(socket.AF_INET, stype)
    holder.bind(("127.0.0.1", 0))
    if kind == "tcpin":
        holder.listen()
    port = holder.getsockname()[1]
    try:
        with pytest.raises(LinkOpenError) as info:
            await open_link(f"{kind}:127.0.0.1:{port}", name="platform")
        text = str(info.value)
        assert "\n" not in text and "platform" in text and str(port) in text
        assert "in use" in text.lower()
    finally:
        holder.close()


@pytest.mark.parametrize("url", ["udp:no-such-host.invalid:14550", "tcp:no-such-host.invalid:1"])
async def test_bad_host_is_an_open_error(url: str) -> None:
    with pytest.raises(LinkOpenError) as info:
        await open_link(url)
    assert "\n" not in str(info.value)
