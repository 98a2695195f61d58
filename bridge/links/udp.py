"""UDP backends: ``udp:`` listens and serves one pinned peer (``bridge.links.peers``: the
first heard, or ``?peer=``; datagrams from anyone else are dropped and reported as foreign),
``udpout:`` sends to one peer and receives its replies on the same socket.

UDP has no connection to lose, so these links stay up; ICMP errors ("connection refused"
when nobody listens yet) are counted as errors without taking the link down.
"""

from __future__ import annotations

import asyncio
import socket
from typing import Final

from bridge.links.base import Backend, Sink
from bridge.links.events import describe
from bridge.links.peers import Address, PeerPin, address_text
from bridge.links.url import LinkUrl

WRITE_LIMIT: Final = 256 * 1024


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, owner: _UdpBackend) -> None:
        self._owner = owner

    def datagram_received(self, data: bytes, addr: Address) -> None:
        self._owner.datagram(data, addr)

    def error_received(self, exc: Exception) -> None:
        self._owner.errors += 1

    def connection_lost(self, exc: Exception | None) -> None:
        self._owner.closed(exc)


class _UdpBackend(Backend):
    def __init__(self, url: LinkUrl) -> None:
        assert url.host is not None and url.port is not None
        self._host = url.host
        self._port = url.port
        self._transport: asyncio.DatagramTransport | None = None
        self._sink: Sink | None = None
        self.errors = 0

    def datagram(self, data: bytes, addr: Address) -> None:
        if self._sink is not None:
            self._sink.received(data)

    def closed(self, exc: Exception | None) -> None:
        if self._transport is not None and self._sink is not None:
            self._transport = None
            self._sink.lost(describe(exc) if exc else "socket closed")

    def congested(self) -> bool:
        """The socket's send buffer is full and asyncio holds more than ``WRITE_LIMIT``."""
        t = self._transport
        if t is None:
            return False
        size = getattr(t, "get_write_buffer_size", lambda: 0)()  # not in DatagramTransport's ABC
        return int(size) > WRITE_LIMIT

    def close(self) -> None:
        transport, self._transport = self._transport, None
        if transport is not None:
            transport.close()

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._transport is None:
            return None
        name = self._transport.get_extra_info("sockname")
        return (str(name[0]), int(name[1])) if name else None


class UdpListenBackend(_UdpBackend):
    """Binds HOST:PORT; serves the pinned peer and drops every other sender's datagrams.

    Sends go to the pinned peer (none before one is heard, unless ``?peer=HOST:PORT``). The
    first datagram from a newly pinned peer is announced as ``peer_up``; a datagram from
    anyone else goes to ``Sink.foreign``, never to ``Sink.received``.
    """

    def __init__(self, url: LinkUrl) -> None:
        super().__init__(url)
        self.pin = PeerPin.from_url(url)

    @property
    def peer_addr(self) -> Address | None:
        """Where sends go: the pinned peer's address."""
        return self.pin.address

    async def open(self, sink: Sink) -> None:
        loop = asyncio.get_running_loop()
        self._sink = sink
        transport, _ = await loop.create_datagram_endpoint(
            lambda: _Protocol(self), local_addr=(self._host, self._port)
        )
        self._transport = transport

    def datagram(self, data: bytes, addr: Address) -> None:
        sink = self._sink
        if sink is None:
            return
        verdict = self.pin.admit(addr, asyncio.get_running_loop().time())
        if verdict == "foreign":
            where = address_text(addr)
            sink.foreign(where, f"datagrams from {where} dropped (pinned to {self.pin.describe()})")
            return
        if verdict == "new":
            sink.peer("peer_up", address_text(addr))
        elif verdict == "moved":
            assert self.pin.previous is not None
            was = f"pin moved from {address_text(self.pin.previous)}"
            sink.peer("peer_up", f"{address_text(addr)} ({was}, silent {self.pin.silent_s:.1f} s)")
        super().datagram(data, addr)

    def write(self, data: bytes) -> bool:
        peer = self.pin.address
        if self._transport is None or peer is None or self.congested():
            return False
        self._transport.sendto(data, peer)
        return True


class UdpOutBackend(_UdpBackend):
    """Sends to HOST:PORT from an ephemeral port; the peer's replies arrive on it."""

    async def open(self, sink: Sink) -> None:
        loop = asyncio.get_running_loop()
        self._sink = sink
        transport, _ = await loop.create_datagram_endpoint(
            lambda: _Protocol(self), remote_addr=(self._host, self._port)
        )
        sock = transport.get_extra_info("socket")
        if sock is not None and sock.family == socket.AF_INET:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        self._transport = transport

    def write(self, data: bytes) -> bool:
        if self._transport is None or self.congested():
            return False
        self._transport.sendto(data)
        return True
