"""A station's listening links serve their pinned peer; a stranger on the port changes nothing."""

from __future__ import annotations

import asyncio
import socket
from collections.abc import Iterator

import pytest
from link_helpers import wait_for
from mav_helpers import Sender, targets

from bridge.station.station import LinkEvent, LinkSpec, PlatformMessage, Station, VehicleMessage
from protocol import encode

SPRAY = 40


@pytest.fixture
def peer_and_stranger() -> Iterator[tuple[socket.socket, socket.socket]]:
    socks = []
    for _ in range(2):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        socks.append(s)
    yield socks[0], socks[1]
    for s in socks:
        s.close()


def _message(role: str, i: int) -> bytes:
    """A valid message of the link's kind (the stranger's are as good as the peer's)."""
    if role == "vehicle":
        return Sender(1, 1).heartbeat(custom_mode=i, armed=True)
    return encode(targets(i % 256), i % 256)


@pytest.mark.parametrize("role", ["vehicle", "platform"])
async def test_a_stranger_spraying_the_port_neither_steers_nor_feeds_the_station(
    role: str, peer_and_stranger: tuple[socket.socket, socket.socket]
) -> None:
    peer, stranger = peer_and_stranger
    station = Station([LinkSpec("link", "udp:127.0.0.1:0", role)])
    kind = VehicleMessage if role == "vehicle" else PlatformMessage
    sub = station.subscribe("t", maxsize=10_000, kinds=[kind, LinkEvent])
    loop = asyncio.get_running_loop()
    async with station:
        addr = station.links["link"].local_address
        assert addr is not None
        peer.sendto(_message(role, 0), addr)
        await wait_for(lambda: station.link_stats("link").messages == 1)
        for i in range(SPRAY):
            stranger.sendto(_message(role, i + 1), addr)
            await asyncio.sleep(0)  # let the station read it before it answers
            assert station.send("link", b"reply %d" % i)
        replies = [await asyncio.wait_for(loop.sock_recv(peer, 100), 10) for _ in range(SPRAY)]
        await wait_for(lambda: station.link_stats("link").foreign == SPRAY)
        snap = station.link_stats("link")
        events = sub.drain()
    assert replies == [b"reply %d" % i for i in range(SPRAY)]
    with pytest.raises(BlockingIOError):
        stranger.recv(100)
    assert snap.messages == 1 and snap.bytes_in == len(_message(role, 0))
    assert [type(e) for e in events if not isinstance(e, LinkEvent)] == [kind]
    foreign = [e for e in events if isinstance(e, LinkEvent) and e.kind == "foreign"]
    port, peer_port = stranger.getsockname()[1], peer.getsockname()[1]
    assert [e.detail for e in foreign] == [
        f"datagrams from 127.0.0.1:{port} dropped (pinned to 127.0.0.1:{peer_port})"
    ]
    assert "foreign 40" in snap.line()


async def test_a_configured_peer_is_answered_before_it_speaks_and_strangers_never(
    peer_and_stranger: tuple[socket.socket, socket.socket],
) -> None:
    peer, stranger = peer_and_stranger
    url = f"udp:127.0.0.1:0?peer=127.0.0.1:{peer.getsockname()[1]}"
    station = Station([LinkSpec("vehicle", url, "vehicle")])
    loop = asyncio.get_running_loop()
    async with station:
        addr = station.links["vehicle"].local_address
        assert addr is not None
        stranger.sendto(Sender(1, 1).heartbeat(), addr)  # heard first, and still not the peer
        await wait_for(lambda: station.link_stats("vehicle").foreign == 1)
        assert station.send("vehicle", Sender(255, 190).heartbeat())
        data = await asyncio.wait_for(loop.sock_recv(peer, 1024), 10)
        assert data[0] == 0xFD
        peer.sendto(Sender(1, 1).heartbeat(), addr)
        await wait_for(lambda: station.link_stats("vehicle").messages == 1)
    assert station.vehicle().snapshot(loop.time()).heartbeat_age_s is not None
