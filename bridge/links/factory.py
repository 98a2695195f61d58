"""``make_link`` / ``open_link``: a URL (text or parsed) to a Link with the right backend."""

from __future__ import annotations

from bridge.links.base import Backend, Backoff, Link
from bridge.links.events import DataCallback, EventCallback
from bridge.links.memory import MemoryBackend
from bridge.links.serial_link import SerialBackend
from bridge.links.tcp import TcpClientBackend, TcpServerBackend
from bridge.links.udp import UdpListenBackend, UdpOutBackend
from bridge.links.url import LinkUrl, parse_link_url


def make_backend(url: LinkUrl, *, serial_watch_s: float = 1.0) -> Backend:
    """The backend for a parsed URL."""
    if url.kind == "serial":
        return SerialBackend(url, watch_interval_s=serial_watch_s)
    if url.kind == "udp":
        return UdpListenBackend(url)
    if url.kind == "udpout":
        return UdpOutBackend(url)
    if url.kind == "tcp":
        return TcpClientBackend(url)
    if url.kind == "tcpin":
        return TcpServerBackend(url)
    return MemoryBackend(url)


def make_link(
    url: str | LinkUrl,
    *,
    name: str | None = None,
    baud: int | None = None,
    on_data: DataCallback | None = None,
    on_event: EventCallback | None = None,
    backoff: Backoff | None = None,
    serial_watch_s: float = 1.0,
) -> Link:
    """A Link, not yet open. Raises ``LinkUrlError`` for a bad URL."""
    parsed = url if isinstance(url, LinkUrl) else parse_link_url(url, baud)
    backend = make_backend(parsed, serial_watch_s=serial_watch_s)
    return Link(
        name or parsed.text,
        parsed,
        backend,
        on_data=on_data,
        on_event=on_event,
        backoff=backoff,
    )


async def open_link(
    url: str | LinkUrl,
    *,
    name: str | None = None,
    baud: int | None = None,
    on_data: DataCallback | None = None,
    on_event: EventCallback | None = None,
    backoff: Backoff | None = None,
    serial_watch_s: float = 1.0,
) -> Link:
    """A Link, opened. Raises ``LinkUrlError`` or ``LinkOpenError`` (both one line)."""
    link = make_link(
        url,
        name=name,
        baud=baud,
        on_data=on_data,
        on_event=on_event,
        backoff=backoff,
        serial_watch_s=serial_watch_s,
    )
    await link.open()
    return link


def memory_pair(
    bus: str, *, baud: int | None = None, backoff: Backoff | None = None
) -> tuple[Link, Link]:
    """Two unopened in-process links on the bus ``memory:BUS``, named ``BUS.a`` and ``BUS.b``.

    ``baud`` gives both a nominal serial rate (for code that computes transmission times).
    """
    url = parse_link_url(f"memory:{bus}")
    return (
        Link(f"{bus}.a", url, MemoryBackend(url, baud), backoff=backoff),
        Link(f"{bus}.b", url, MemoryBackend(url, baud), backoff=backoff),
    )
