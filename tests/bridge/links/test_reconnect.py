"""Reconnection with back-off: a TCP server that drops and comes back, a client that waits."""

from __future__ import annotations

import asyncio
import socket

from link_helpers import FAST, Recorder, wait_for

from bridge.links import Backoff, MemoryBackend, make_link, memory_pair, open_link


def free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = int(s.getsockname()[1])
    s.close()
    return port


class Server:
    """A TCP server a test can stop and restart on the same port; sends a greeting."""

    def __init__(self, port: int, greeting: bytes) -> None:
        self.port = port
        self.greeting = greeting
        self.server: asyncio.Server | None = None
        self.writers: list[asyncio.StreamWriter] = []

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.writers.append(writer)
        writer.write(self.greeting)
        await writer.drain()

    async def start(self) -> None:
        self.server = await asyncio.start_server(
            self._serve, "127.0.0.1", self.port, reuse_address=True
        )

    async def stop(self) -> None:
        assert self.server is not None
        self.server.close()
        for w in self.writers:
            w.close()
        self.writers.clear()
        await self.server.wait_closed()


async def test_tcp_server_drops_and_comes_back(recorder: Recorder) -> None:
    port = free_port()
    server = Server(port, b"hello")
    await server.start()
    link = await open_link(
        f"tcp:127.0.0.1:{port}", on_data=recorder.data, on_event=recorder.event, backoff=FAST
    )
    try:
        await wait_for(lambda: recorder.received == b"hello")
        await server.stop()
        await wait_for(lambda: "down" in recorder.kinds())
        await wait_for(lambda: recorder.kinds().count("error") >= 2)  # refused while away
        await server.start()
        await wait_for(lambda: recorder.received == b"hellohello")
        kinds = recorder.kinds()
        assert kinds[0] == "up" and kinds.count("up") == 2 and kinds.count("down") == 1
        down = next(e for e in recorder.events if e.kind == "down")
        back = [e for e in recorder.events if e.kind == "up"][1]
        assert back.t > down.t  # the gap is on record, in loop time
    finally:
        await link.close()
        await server.stop()


async def test_backoff_grows_to_its_cap(recorder: Recorder) -> None:
    port = free_port()
    link = await open_link(
        f"tcp:127.0.0.1:{port}",
        on_event=recorder.event,
        backoff=Backoff(initial_s=0.01, max_s=0.04),
    )
    try:
        assert not link.is_up  # a client whose server is not up yet is not an error
        await wait_for(lambda: recorder.kinds().count("reconnecting") >= 5)
        delays = [e.detail for e in recorder.events if e.kind == "reconnecting"]
        assert delays[:5] == [f"retry in {d:g} s" for d in (0.01, 0.02, 0.04, 0.04, 0.04)]
    finally:
        await link.close()
    n = len(recorder.events)
    await asyncio.sleep(0.1)
    assert len(recorder.events) == n  # closed means quiet


async def test_client_connects_once_the_server_appears(recorder: Recorder) -> None:
    port = free_port()
    link = await open_link(
        f"tcp:127.0.0.1:{port}", on_data=recorder.data, on_event=recorder.event, backoff=FAST
    )
    server = Server(port, b"late")
    try:
        await wait_for(lambda: "error" in recorder.kinds())
        await server.start()
        await wait_for(lambda: recorder.received == b"late")
        assert link.is_up
    finally:
        await link.close()
        await server.stop()


async def test_memory_bus_and_its_drop(recorder: Recorder) -> None:
    a = make_link("memory:t1", name="a", backoff=FAST)
    b = make_link(
        "memory:t1", name="b", on_data=recorder.data, on_event=recorder.event, backoff=FAST
    )
    async with a, b:
        assert a.send(b"xyz")
        await wait_for(lambda: recorder.received == b"xyz")
        MemoryBackend.drop("t1", stay_down=True)
        assert not b.is_up and "down" in recorder.kinds()
        await wait_for(lambda: "error" in recorder.kinds())
        MemoryBackend.restore("t1")
        await wait_for(lambda: a.is_up and b.is_up)
        assert a.send(b"!")
        await wait_for(lambda: recorder.received == b"xyz!")


async def test_memory_pair_both_ways(recorder: Recorder) -> None:
    a, b = memory_pair("pair", baud=57600)
    b.on_data = recorder.data
    got: list[bytes] = []
    a.on_data = lambda data, now: got.append(data)
    async with a, b:
        assert a.baud == 57600 and a.transmission_time_s(57) == 57 * 10 / 57600
        assert a.send(b"ping") and b.send(b"pong")
        await wait_for(lambda: recorder.received == b"ping" and got == [b"pong"])
    assert not a.send(b"closed")


async def test_a_server_that_hangs_up_at_once_is_retried(recorder: Recorder) -> None:
    accepted = 0

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        nonlocal accepted
        accepted += 1
        if accepted > 3:
            writer.write(b"finally")
            await writer.drain()
        else:
            writer.close()

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    link = await open_link(
        f"tcp:127.0.0.1:{port}", on_data=recorder.data, on_event=recorder.event, backoff=FAST
    )
    try:
        await wait_for(lambda: recorder.received == b"finally")
        assert link.is_up and link.counters.ups == 4 and link.counters.downs == 3
        kinds = recorder.kinds()
        assert kinds.count("up") == 4 and kinds.count("down") == 3
    finally:
        await link.close()
        server.close()
        await server.wait_closed()
