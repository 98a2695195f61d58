"""One link URL syntax, the same as pymavlink's and MAVProxy's, parsed into a typed value.

Accepted forms:

- ``serial:/dev/ttyUSB0:57600`` (or ``serial:/dev/ttyUSB0`` with the baud from the caller), or
  a bare device path ``/dev/ttyUSB0`` (also ``/dev/ttyUSB0:57600`` and ``COM3``).
- ``udp:HOST:PORT`` listen (alias ``udpin:``); replies go to the last peer heard from.
- ``udpout:HOST:PORT`` send (alias ``udpbcast:`` is not accepted: broadcast needs options).
- ``tcp:HOST:PORT`` client (alias ``tcpout:``), ``tcpin:HOST:PORT`` server.
- ``memory:NAME`` an in-process pair for tests (see ``bridge.links.memory``).

An empty HOST means every interface for a listener and 127.0.0.1 for a sender. IPv6 hosts go
in brackets: ``udp:[::1]:14550``. A listener on port 0 binds any free port (tests read it back
from ``Link.local_address``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal

LinkKind = Literal["serial", "udp", "udpout", "tcp", "tcpin", "memory"]

DEFAULT_BAUD: Final = 57600
FORMS: Final = (
    "serial:DEVICE[:BAUD], DEVICE (bare path), udp:HOST:PORT (listen), "
    "udpout:HOST:PORT (send), tcp:HOST:PORT (client), tcpin:HOST:PORT (server)"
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
    """A parsed link URL. ``baud`` is None for sockets; ``device`` None for sockets."""

    kind: LinkKind
    host: str | None
    port: int | None
    device: str | None
    baud: int | None
    text: str

    @property
    def is_listener(self) -> bool:
        """True for links that wait for peers (udp listen, tcp server)."""
        return self.kind in _LISTENERS

    def __str__(self) -> str:
        if self.kind == "serial":
            return f"serial:{self.device}:{self.baud}"
        if self.kind == "memory":
            return f"memory:{self.device}"
        host = f"[{self.host}]" if self.host and ":" in self.host else self.host
        return f"{self.kind}:{host}:{self.port}"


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
    return _host_port(text, kind, rest)
