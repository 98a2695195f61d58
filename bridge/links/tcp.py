"""TCP backends: ``tcp:`` a client that reconnects with back-off, ``tcpin:`` a server that
serves one client at a time, the pinned peer (``bridge.links.peers``): the first to connect,
or one from ``?peer=HOST``. Further clients are refused (closed at once, reported as foreign)
while it is connected, unless it has been silent for the pin's ``repin_s``; a client that
leaves frees the pin, so a peer that reconnects is served again.

A send never blocks: when a peer's write buffer holds more than ``WRITE_LIMIT`` bytes (a
stalled reader), the bytes are dropped for that peer and ``write`` reports it.
"""

from __future__ import annotations

import asyncio
import socket
from collections.abc import Callable
from typing import Final

from bridge.links.base import Backend, Sink
from bridge.links.events import describe
from bridge.links.peers import PeerPin, address_text, host_key
from bridge.links.url import LinkUrl

WRITE_LIMIT: Final = 256 * 1024


class _Stream(asyncio.Protocol):
    """One TCP connection; reports data and its end to the owner."""

    def __init__(self, sink: Sink, on_lost: Callable[[_Stream, Exception | None], None]) -> None:
        self._sink = sink
        self._on_lost = on_lost
        self.transport: asyncio.Transport | None = None
        self.peer = "?"
        self.address: tuple[str, int] = ("?", 0)

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self.transport = transport
        sock = transport.get_extra_info("socket")
        if sock is not None:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        name = transport.get_extra_info("peername")
        if name:
            self.address = (str(name[0]), int(name[1]))
            self.peer = address_text(name)

    def data_received(self, data: bytes) -> None:
        self._sink.received(data)

    def eof_received(self) -> bool | None:
        return False  # close our side too

    def connection_lost(self, exc: Exception | None) -> None:
        self._on_lost(self, exc)

    def write(self, data: bytes) -> bool:
        t = self.transport
        if t is None or t.is_closing() or t.get_write_buffer_size() > WRITE_LIMIT:
            return False
        t.write(data)
        return True

    def close(self) -> None:
        if self.transport is not None:
            self.transport.close()


class TcpClientBackend(Backend):
    """Connects to HOST:PORT; a refused or dropped connection is retried by the Link."""

    def __init__(self, url: LinkUrl) -> None:
        assert url.host is not None and url.port is not None
        self._host = url.host
        self._port = url.port
        self._stream: _Stream | None = None
        self._sink: Sink | None = None

    async def open(self, sink: Sink) -> None:
        loop = asyncio.get_running_loop()
        self._sink = sink
        _, stream = await loop.create_connection(
            lambda: _Stream(sink, self._lost), self._host, self._port
        )
        self._stream = stream

    def _lost(self, stream: _Stream, exc: Exception | None) -> None:
        if stream is self._stream and self._sink is not None:
            self._stream = None
            self._sink.lost(describe(exc) if exc else "peer closed the connection")

    def retry_first_open(self, exc: OSError) -> bool:
        return not isinstance(exc, socket.gaierror)  # a bad host name will not get better

    def write(self, data: bytes) -> bool:
        return self._stream is not None and self._stream.write(data)

    def close(self) -> None:
        stream, self._stream = self._stream, None
        if stream is not None:
            stream.close()

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._stream is None or self._stream.transport is None:
            return None
        name = self._stream.transport.get_extra_info("sockname")
        return (str(name[0]), int(name[1])) if name else None


class _ServerStream(_Stream):
    """A client of the server: the owner admits it (or refuses it) as it connects."""

    def __init__(self, owner: TcpServerBackend, sink: Sink) -> None:
        super().__init__(sink, owner._lost)
        self._owner = owner
        self.admitted = False

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        super().connection_made(transport)
        self.admitted = self._owner._admit(self)
        if not self.admitted:
            transport.close()

    def data_received(self, data: bytes) -> None:
        if self.admitted:
            self._owner.pin.heard(asyncio.get_running_loop().time())
            super().data_received(data)


class TcpServerBackend(Backend):
    """Listens on HOST:PORT for its one pinned client; the server itself never drops."""

    def __init__(self, url: LinkUrl) -> None:
        assert url.host is not None and url.port is not None
        self._host = url.host
        self._port = url.port
        self._server: asyncio.Server | None = None
        self._clients: set[_Stream] = set()
        self._sink: Sink | None = None
        self.pin = PeerPin.from_url(url)

    @property
    def clients(self) -> int:
        return len(self._clients)

    async def open(self, sink: Sink) -> None:
        loop = asyncio.get_running_loop()
        self._sink = sink
        self._server = await loop.create_server(
            lambda: _ServerStream(self, sink), self._host, self._port, reuse_address=True
        )

    def _admit(self, stream: _Stream) -> bool:
        """Pin a connecting client, or refuse it (False) as foreign."""
        sink = self._sink
        if sink is None:
            return False
        verdict = self.pin.admit(stream.address, asyncio.get_running_loop().time())
        if verdict == "foreign":
            why = f"connection from {stream.peer} refused (pinned to {self.pin.describe()})"
            sink.foreign(host_key(stream.address[0]), why)
            return False
        if verdict == "moved":
            for old in list(self._clients):  # silent for repin_s: make way for the new client
                self._clients.discard(old)
                old.close()
                sink.peer("peer_down", f"{old.peer}: silent {self.pin.silent_s:.1f} s, replaced")
        self._clients.add(stream)
        sink.peer("peer_up", stream.peer)
        return True

    def _lost(self, stream: _Stream, exc: Exception | None) -> None:
        if stream in self._clients:
            self._clients.discard(stream)
            self.pin.release()
            if self._sink is not None:
                why = describe(exc) if exc else "closed"
                self._sink.peer("peer_down", f"{stream.peer}: {why}")

    def write(self, data: bytes) -> bool:
        sent = [client.write(data) for client in list(self._clients)]
        return any(sent)

    def close(self) -> None:
        for client in list(self._clients):
            client.close()
        self._clients.clear()
        server, self._server = self._server, None
        if server is not None:
            server.close()

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._server is None or not self._server.sockets:
            return None
        name = self._server.sockets[0].getsockname()
        return (str(name[0]), int(name[1]))
