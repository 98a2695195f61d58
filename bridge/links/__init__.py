"""Link transports behind one URL syntax and one seam.

Usage (a simulator sending, a station receiving)::

    link = await open_link("udpout:127.0.0.1:14600", name="platform")
    link.send(frame)                       # never blocks; False if it cannot take the bytes
    ...
    link = await open_link("udp::14600", on_data=lambda data, now: ..., on_event=print)
    await link.close()

``on_data(data, now)`` gets each chunk with its arrival time (``loop.time()``, stamped once);
``on_event(LinkEvent)`` gets up / down / reconnecting / error / peer_up / peer_down /
foreign. Listeners (``udp:``, ``tcpin:``) serve one pinned peer (``bridge.links.peers``);
what anyone else sends is dropped and counted in ``Link.counters.foreign``.
``Link.baud`` is the serial rate (None for sockets) and ``Link.transmission_time_s(n)`` the
time n bytes take on the wire (n * 10 / baud). Errors: ``LinkUrlError`` (a ValueError) for a
bad URL, ``LinkOpenError`` (an OSError) when a link cannot be opened; both are one line.
"""

from bridge.links.base import Backend, Backoff, Link, LinkCounters, Sink
from bridge.links.events import DataCallback, EventCallback, LinkEvent, LinkEventKind, LinkOpenError
from bridge.links.factory import make_link, memory_pair, open_link
from bridge.links.memory import MemoryBackend
from bridge.links.url import DEFAULT_BAUD, FORMS, LinkKind, LinkUrl, LinkUrlError, parse_link_url

__all__ = [
    "DEFAULT_BAUD",
    "FORMS",
    "Backend",
    "Backoff",
    "DataCallback",
    "EventCallback",
    "Link",
    "LinkCounters",
    "LinkEvent",
    "LinkEventKind",
    "LinkKind",
    "LinkOpenError",
    "LinkUrl",
    "LinkUrlError",
    "MemoryBackend",
    "Sink",
    "make_link",
    "memory_pair",
    "open_link",
    "parse_link_url",
]
