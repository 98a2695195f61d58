"""One link URL syntax, the same as pymavlink's and MAVProxy's, parsed into a typed value.

Accepted forms:

- ``serial:/dev/ttyUSB0:57600`` (or ``serial:/dev/ttyUSB0`` with the baud from the caller), or
  a bare device path ``/dev/ttyUSB0`` (also ``/dev/ttyUSB0:57600`` and ``COM3``).
- ``udp:HOST:PORT`` listen (alias ``udpin:``); replies go to the pinned peer (the first heard).
- ``udpout:HOST:PORT`` send (alias ``udpbcast:`` is not accepted: broadcast needs options).
- ``tcp:HOST:PORT`` client (alias ``tcpout:``), ``tcpin:HOST:PORT`` server.
- ``memory:NAME`` an in-process pair for tests (see ``bridge.links.memory``).

Listeners take options after ``?``, joined by ``&`` (see ``bridge.links.peers``):
``peer=HOST[:PORT]`` accepts only that peer (an IP address; with a port, a UDP listener can
send before it has heard anything, and the pin never moves), and ``repin=SECONDS`` (or
``never``) lets the pin move to a new peer once the pinned one has been silent that long.

An empty HOST means every interface for a listener and 127.0.0.1 for a sender. IPv6 hosts go
in brackets: ``udp:[::1]:14550``. A listener on port 0 binds any free port (tests read it back
from ``Link.local_address``).
"""

from __future__ import annotations

import ipaddress
import math
from dataclasses import dataclass
from typing import Final, Literal

LinkKind = Literal["serial", "udp", "udpout", "tcp", "tcpin", "memory"]

DEFAULT_BAUD: Final = 57600
FORMS: Final = (
    "serial:DEVICE[:BAUD], DEVICE (bare path), udp:HOST:PORT (listen), "
    "udpout:HOST:PORT (send), tcp:HOST:PORT (client), tcpin:HOST:PORT (server), "
    "listeners with ?peer=HOST[:PORT]&repin=SECONDS|never"
)

_ALIASES: Final[dict[str, LinkKind]] = {
    "serial": "serial",
    "udp": "udp",
    "udpin": "udp",
    "udpout": "udpout",
    "tcp": "tcp",
    "tcpout": "tcp",
    "tcpin": "tcpin",
    "memory": "memory",
}
_LISTENERS: Final = ("udp", "tcpin")


class LinkUrlError(ValueError):
    """A link URL that cannot be parsed; the message is one line showing the accepted forms."""

    def __init__(self, text: str, why: str) -> None:
        super().__init__(f"bad link URL {text!r}: {why}; accepted forms: {FORMS}")
        self.text = text
        self.why = why


@dataclass(frozen=True, slots=True)
class LinkUrl:
    """A parsed link URL. ``baud`` is None for sockets; ``device`` None for sockets.

    ``peer_host``/``peer_port``: a listener's configured peer (``?peer=``); ``repin_s``: its
    ``?repin=`` (``math.inf`` for ``never``, None when not given: the default applies).
    """

    kind: LinkKind
    host: str | None
    port: int | None
    device: str | None
    baud: int | None
    text: str
    peer_host: str | None = None
    peer_port: int | None = None
    repin_s: float | None = None

    @property
    def is_listener(self) -> bool:
        """True for links that wait for peers (udp listen, tcp server)."""
        return self.kind in _LISTENERS

    @property
    def real_time(self) -> bool:
        """A serial device that is not a pseudo-terminal: a real line, which no scaled clock
        can speed up (a pseudo-terminal, ``/dev/pts/N``, is a simulator's serial line)."""
        device = self.device or ""
        return self.kind == "serial" and not device.startswith("/dev/pts/")

    def __str__(self) -> str:
        if self.kind == "serial":
            return f"serial:{self.device}:{self.baud}"
        if self.kind == "memory":
            return f"memory:{self.device}"
        return f"{self.kind}:{_join(self.host, self.port)}{self._options()}"

    def _options(self) -> str:
        options = []
        if self.peer_host is not None:
            options.append(f"peer={_join(self.peer_host, self.peer_port)}")
        if self.repin_s is not None:
            options.append(f"repin={'never' if math.isinf(self.repin_s) else f'{self.repin_s:g}'}")
        return "?" + "&".join(options) if options else ""


def _join(host: str | None, port: int | None) -> str:
    text = f"[{host}]" if host and ":" in host else str(host)
    return text if port is None else f"{text}:{port}"


def _baud(text: str, value: str) -> int:
    if not value.isdigit() or not 50 <= int(value) <= 20_000_000:
        raise LinkUrlError(text, f"baud {value!r} is not a rate between 50 and 20000000")
    return int(value)


def _serial(text: str, rest: str, baud: int | None) -> LinkUrl:
    device, sep, tail = rest.rpartition(":")
    if sep and tail.isdigit() and device:
        rate = _baud(text, tail)
    else:
        device, rate = rest, baud if baud is not None else DEFAULT_BAUD
        if baud is not None:
            rate = _baud(text, str(baud))
    if not device:
        raise LinkUrlError(text, "no serial device")
    return LinkUrl("serial", None, None, device, rate, text)


def _host_port(text: str, kind: LinkKind, rest: str) -> LinkUrl:
    if rest.startswith("["):
        host, sep, port = rest[1:].partition("]:")
        if not sep:
            raise LinkUrlError(text, "IPv6 host needs the form [HOST]:PORT")
    else:
        host, sep, port = rest.rpartition(":")
        if not sep:
            raise LinkUrlError(text, f"{kind} needs HOST:PORT")
        if ":" in host:
            raise LinkUrlError(text, "put an IPv6 host in brackets")
    low = 0 if kind in _LISTENERS else 1  # a listener on port 0 takes any free port
    if not port.isdigit() or not low <= int(port) < 65536:
        raise LinkUrlError(text, f"port {port!r} is not a number from {low} to 65535")
    if not host:
        host = "0.0.0.0" if kind in _LISTENERS else "127.0.0.1"
    return LinkUrl(kind, host, int(port), None, None, text)


def _peer(text: str, value: str) -> tuple[str, int | None]:
    if value.startswith("["):
        host, sep, port = value[1:].partition("]")
        if not sep or (port and not port.startswith(":")):
            raise LinkUrlError(text, "IPv6 peer needs the form [HOST] or [HOST]:PORT")
        port = port[1:]
    elif value.count(":") > 1:
        raise LinkUrlError(text, "put an IPv6 peer in brackets")
    else:
        host, _, port = value.partition(":")
    try:
        ipaddress.ip_address(host)
    except ValueError:
        raise LinkUrlError(text, f"peer {host!r} is not an IP address") from None
    if not port:
        return host, None
    if not port.isdigit() or not 1 <= int(port) < 65536:
        raise LinkUrlError(text, f"peer port {port!r} is not a number from 1 to 65535")
    return host, int(port)


def _repin(text: str, value: str) -> float:
    if value == "never":
        return math.inf
    try:
        seconds = float(value)
    except ValueError:
        seconds = math.nan
    if not (math.isfinite(seconds) and seconds > 0):
        raise LinkUrlError(text, f"repin {value!r} is not a positive number of seconds or never")
    return seconds


def _options(text: str, url: LinkUrl, query: str) -> LinkUrl:
    """A listener's ``?peer=HOST[:PORT]&repin=SECONDS`` options."""
    if not url.is_listener:
        why = f"{url.kind} takes no options (peer= and repin= are for listeners)"
        raise LinkUrlError(text, why)
    given: dict[str, str] = {}
    for item in query.split("&"):
        key, sep, value = item.partition("=")
        if key not in ("peer", "repin") or not sep or not value:
            raise LinkUrlError(text, f"option {item!r} is not peer=HOST[:PORT] or repin=SECONDS")
        if key in given:
            raise LinkUrlError(text, f"option {key}= given twice")
        given[key] = value
    host, port = _peer(text, given["peer"]) if "peer" in given else (None, None)
    repin = _repin(text, given["repin"]) if "repin" in given else None
    if port is not None and repin is not None:
        raise LinkUrlError(text, "repin= cannot move a peer configured with its port")
    return LinkUrl(url.kind, url.host, url.port, None, None, text, host, port, repin)


def _looks_like_device(text: str) -> bool:
    return text.startswith(("/", "./", "../")) or text.upper().startswith("COM")


def parse_link_url(text: str, baud: int | None = None) -> LinkUrl:
    """Parse a link URL; ``baud`` applies to a serial device given without one."""
    if not isinstance(text, str) or not text.strip():
        raise LinkUrlError(str(text), "empty")
    text = text.strip()
    scheme, sep, rest = text.partition(":")
    kind = _ALIASES.get(scheme.lower()) if sep else None
    if kind is None:
        if _looks_like_device(text):
            return _serial(text, text, baud)
        raise LinkUrlError(text, f"unknown scheme {scheme!r}" if sep else "no scheme")
    if kind == "serial":
        return _serial(text, rest, baud)
    if kind == "memory":
        if not rest:
            raise LinkUrlError(text, "memory needs a name")
        return LinkUrl("memory", None, None, rest, None, text)
    rest, sep, query = rest.partition("?")
    url = _host_port(text, kind, rest)
    return _options(text, url, query) if sep else url
