"""Listeners pinned to one peer: the pin's rules (sans-IO), then over real loopback sockets."""

from __future__ import annotations

import asyncio
import socket
from collections.abc import Iterator

import pytest
from link_helpers import Recorder, wait_for

from bridge.clock import run
from bridge.links import Link, LinkUrlError, open_link, parse_link_url
from bridge.links.peers import DEFAULT_REPIN_S, PeerPin

A = ("127.0.0.1", 40001)
B = ("127.0.0.1", 40002)
C = ("10.0.0.9", 40001)


# --- the pin's rules ----------------------------------------------------------------------


def test_the_first_peer_heard_is_pinned_and_others_are_foreign() -> None:
    pin = PeerPin()
    assert pin.address is None and pin.describe() == "nobody"
    assert pin.admit(A, 0.0) == "new"
    assert [pin.admit(a, t) for a, t in [(A, 0.1), (B, 0.2), (C, 0.3), (A, 0.4)]] == [
        "pinned",
        "foreign",
        "foreign",
        "pinned",
    ]
    assert pin.address == A and pin.describe() == "127.0.0.1:40001"


def test_the_pin_moves_only_after_the_pinned_peer_has_been_silent() -> None:
    pin = PeerPin(repin_s=3.0)
    pin.admit(A, 10.0)
    assert pin.admit(B, 12.9) == "foreign"  # A was heard 2.9 s ago
    assert pin.admit(A, 13.0) == "pinned"
    assert pin.admit(B, 15.9) == "foreign"
    assert pin.admit(B, 16.0) == "moved"
    assert pin.address == B and pin.previous == A and pin.silent_s == pytest.approx(3.0)
    assert pin.admit(A, 16.1) == "foreign"  # the old peer is now the stranger


def test_the_default_repin_and_never() -> None:
    pin = PeerPin()
    pin.admit(A, 0.0)
    assert pin.repin_s == DEFAULT_REPIN_S
    assert pin.admit(B, DEFAULT_REPIN_S) == "moved"
    never = PeerPin(repin_s=float("inf"))
    never.admit(A, 0.0)
    assert never.admit(B, 1e9) == "foreign"


def test_a_configured_peer_with_its_port_is_pinned_before_anything_and_never_moves() -> None:
    pin = PeerPin("127.0.0.1", 40001)
    assert pin.address == A and pin.fixed
    assert pin.admit(B, 0.0) == "foreign"
    assert pin.admit(A, 1.0) == "new"
    assert pin.admit(B, 1e9) == "foreign"
    pin.release()
    assert pin.address == A


def test_a_configured_host_accepts_any_of_its_ports_and_no_other_host() -> None:
    pin = PeerPin("127.0.0.1", None, repin_s=2.0)
    assert pin.admit(C, 0.0) == "foreign"
    assert pin.address is None and pin.describe() == "127.0.0.1"
    assert pin.admit(A, 0.0) == "new"
    assert pin.admit(C, 100.0) == "foreign"  # silence does not let another host in
    assert pin.admit(B, 100.0) == "moved"


def test_ipv4_mapped_addresses_are_the_same_peer() -> None:
    pin = PeerPin("127.0.0.1", 40001)
    assert pin.admit(("::ffff:127.0.0.1", 40001, 0, 0), 0.0) == "new"


def test_a_released_pin_is_free_for_the_next_peer() -> None:
    pin = PeerPin()
    pin.admit(A, 0.0)
    pin.release()
    assert pin.admit(B, 0.1) == "new"


# --- the URL options ----------------------------------------------------------------------


def test_peer_and_repin_options_parse_and_print_back() -> None:
    url = parse_link_url("udp:0.0.0.0:14550?peer=127.0.0.1:14551")
    assert (url.host, url.port, url.peer_host, url.peer_port, url.repin_s) == (
        "0.0.0.0",
        14550,
        "127.0.0.1",
        14551,
        None,
    )
    url = parse_link_url("tcpin::5760?peer=[::1]&repin=never")
    assert (url.peer_host, url.peer_port, url.repin_s) == ("::1", None, float("inf"))
    assert str(url) == "tcpin:0.0.0.0:5760?peer=[::1]&repin=never"
    again = parse_link_url("udp::1?repin=2.5")
    assert again.repin_s == 2.5 and parse_link_url(str(again)).repin_s == 2.5


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("udp::1?peer=localhost", "not an IP address"),
        ("udp::1?peer=127.0.0.1:0", "peer port"),
        ("udp::1?peer=::1", "brackets"),
        ("udp::1?peer=[::1", "[HOST]"),
        ("udp::1?repin=0", "repin"),
        ("udp::1?repin=nan", "repin"),
        ("udp::1?repin=soon", "repin"),
        ("udp::1?peer=127.0.0.1:9&repin=3", "cannot move"),
        ("udp::1?peer=127.0.0.1&peer=127.0.0.2", "twice"),
        ("udp::1?color=red", "not peer="),
        ("udp::1?", "not peer="),
        ("udpout:127.0.0.1:1?peer=127.0.0.1", "takes no options"),
        ("tcp:127.0.0.1:1?repin=3", "takes no options"),
    ],
)
def test_bad_options_are_one_line_errors(text: str, why: str) -> None:
    with pytest.raises(LinkUrlError) as info:
        parse_link_url(text)
    assert why in info.value.why and "\n" not in str(info.value)


# --- UDP over real sockets ----------------------------------------------------------------


@pytest.fixture
def udp_socks() -> Iterator[list[socket.socket]]:
    socks = []
    for _ in range(3):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        socks.append(s)
    yield socks
    for s in socks:
        s.close()


def _addr(link: Link) -> tuple[str, int]:
    addr = link.local_address
    assert addr is not None
    return addr


async def test_udp_strangers_are_dropped_counted_and_announced_once(
    recorder: Recorder, udp_socks: list[socket.socket]
) -> None:
    peer, stranger, third = udp_socks
    link = await open_link(
        "udp:127.0.0.1:0", name="v", on_data=recorder.data, on_event=recorder.event
    )
    try:
        addr = _addr(link)
        peer.sendto(b"real", addr)
        await wait_for(lambda: recorder.received == b"real")
        for i in range(50):
            stranger.sendto(b"spray%d" % i, addr)
            assert link.send(b"sp%d" % i)
        third.sendto(b"more", addr)
        await wait_for(lambda: link.counters.foreign == 51)
        loop = asyncio.get_running_loop()
        got = [await loop.sock_recv(peer, 100) for _ in range(50)]
        assert got == [b"sp%d" % i for i in range(50)]  # every reply reached the pinned peer
        for s in (stranger, third):
            with pytest.raises(BlockingIOError):
                s.recv(100)
        assert recorder.received == b"real" and link.counters.bytes_in == 4
        foreign = [e.detail for e in recorder.events if e.kind == "foreign"]
        s_port, t_port, p_port = (s.getsockname()[1] for s in (stranger, third, peer))
        assert foreign == [
            f"datagrams from 127.0.0.1:{s_port} dropped (pinned to 127.0.0.1:{p_port})",
            f"datagrams from 127.0.0.1:{t_port} dropped (pinned to 127.0.0.1:{p_port})",
        ]
    finally:
        await link.close()


async def test_udp_configured_peer_is_pinned_before_anything_is_heard(
    recorder: Recorder, udp_socks: list[socket.socket]
) -> None:
    peer, stranger, _ = udp_socks
    port = peer.getsockname()[1]
    link = await open_link(
        f"udp:127.0.0.1:0?peer=127.0.0.1:{port}", on_data=recorder.data, on_event=recorder.event
    )
    try:
        assert link.send(b"first")  # nobody heard yet, and still it knows where to send
        loop = asyncio.get_running_loop()
        assert await loop.sock_recv(peer, 100) == b"first"
        stranger.sendto(b"x", _addr(link))
        await wait_for(lambda: link.counters.foreign == 1)
        peer.sendto(b"real", _addr(link))
        await wait_for(lambda: recorder.received == b"real")
        assert recorder.kinds() == ["up", "foreign", "peer_up"]
    finally:
        await link.close()


def test_udp_pin_moves_to_a_new_port_after_the_peer_was_silent(
    udp_socks: list[socket.socket],
) -> None:
    """A restarted peer (new port) is served again once the old one has been silent 2 s."""
    old, new, _ = udp_socks
    recorder = Recorder()

    async def main() -> None:
        link = await open_link(
            "udp:127.0.0.1:0?repin=2", on_data=recorder.data, on_event=recorder.event
        )
        loop = asyncio.get_running_loop()
        try:
            addr = _addr(link)
            old.sendto(b"a", addr)
            await wait_for(lambda: recorder.received == b"a")
            new.sendto(b"early", addr)  # the old peer spoke just now: refused
            await wait_for(lambda: link.counters.foreign == 1)
            await asyncio.sleep(2.5)
            new.sendto(b"b", addr)
            await wait_for(lambda: recorder.received == b"ab")
            assert link.send(b"to new")
            assert await loop.sock_recv(new, 100) == b"to new"
            old.sendto(b"stale", addr)
            await wait_for(lambda: link.counters.foreign == 2)
            assert recorder.received == b"ab"
        finally:
            await link.close()

    run(main(), speedup=None, io_grace_s=0.002)
    ups = [e.detail for e in recorder.events if e.kind == "peer_up"]
    old_port, new_port = old.getsockname()[1], new.getsockname()[1]
    assert ups[0] == f"127.0.0.1:{old_port}"
    assert ups[1].startswith(f"127.0.0.1:{new_port} (pin moved from 127.0.0.1:{old_port}")
    assert len(ups) == 2


async def test_a_flood_of_sources_is_announced_up_to_a_limit_and_all_counted(
    recorder: Recorder,
) -> None:
    link = await open_link("memory:foreign-cap", on_event=recorder.event)
    try:
        n = Link.MAX_FOREIGN_SOURCES + 10
        for i in range(n):
            link.foreign(f"10.0.0.{i}:1", f"datagrams from 10.0.0.{i}:1 dropped")
            link.foreign(f"10.0.0.{i}:1", "again")
        assert link.counters.foreign == 2 * n
        details = [e.detail for e in recorder.events if e.kind == "foreign"]
        assert len(details) == Link.MAX_FOREIGN_SOURCES + 1
        assert "no more announced" in details[-1]
    finally:
        await link.close()


# --- TCP over real sockets ----------------------------------------------------------------


async def closed_at_once(reader: asyncio.StreamReader) -> bool:
    """The server closed the connection (a FIN, or a reset if our bytes were unread)."""
    try:
        return await reader.read() == b""
    except ConnectionResetError:
        return True


async def test_tcpin_refuses_clients_while_one_is_pinned_and_announces_the_host_once(
    recorder: Recorder,
) -> None:
    link = await open_link("tcpin:127.0.0.1:0", on_data=recorder.data, on_event=recorder.event)
    try:
        addr = _addr(link)
        first = await asyncio.open_connection(*addr)
        await wait_for(lambda: "peer_up" in recorder.kinds())
        refused = [await asyncio.open_connection(*addr) for _ in range(3)]
        for reader, writer in refused:
            writer.write(b"intruder")
            assert await closed_at_once(reader)
            writer.close()
        assert link.counters.foreign == 3
        assert recorder.kinds().count("foreign") == 1  # one host, announced once
        first[1].write(b"ok")
        await first[1].drain()
        await wait_for(lambda: recorder.received == b"ok")
        assert link.counters.bytes_in == 2
        first[1].close()
    finally:
        await link.close()


async def test_tcpin_with_a_configured_peer_refuses_every_other_host(recorder: Recorder) -> None:
    link = await open_link(
        "tcpin:127.0.0.1:0?peer=127.0.0.2", on_data=recorder.data, on_event=recorder.event
    )
    try:
        reader, writer = await asyncio.open_connection(*_addr(link))  # from 127.0.0.1
        writer.write(b"hello")
        assert await closed_at_once(reader)
        writer.close()
        assert link.counters.foreign == 1 and recorder.received == b""
        (detail,) = [e.detail for e in recorder.events if e.kind == "foreign"]
        assert detail.startswith("connection from 127.0.0.1:") and "(pinned to 127.0.0.2)" in detail
    finally:
        await link.close()


def test_tcpin_a_silent_client_makes_way_after_repin() -> None:
    recorder = Recorder()

    async def main() -> None:
        link = await open_link(
            "tcpin:127.0.0.1:0?repin=3", on_data=recorder.data, on_event=recorder.event
        )
        try:
            addr = _addr(link)
            _, stale = await asyncio.open_connection(*addr)  # connects, then says nothing
            await wait_for(lambda: "peer_up" in recorder.kinds())
            await asyncio.sleep(3.5)
            reader, writer = await asyncio.open_connection(*addr)
            writer.write(b"fresh")
            await writer.drain()
            await wait_for(lambda: recorder.received == b"fresh")
            assert link.send(b"back")
            assert await reader.readexactly(4) == b"back"
            writer.close()
            stale.close()
        finally:
            await link.close()

    run(main(), speedup=None, io_grace_s=0.002)
    kinds = recorder.kinds()
    assert kinds[:4] == ["up", "peer_up", "peer_down", "peer_up"]
    assert "replaced" in recorder.events[2].detail and "foreign" not in kinds
