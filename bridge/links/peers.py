"""Which peer a listener answers, sans-IO: the first one heard, or the one configured.

A UDP listener (``udp:``) and a TCP server (``tcpin:``) each serve one peer, the *pin*. It is
the first peer heard (any address, or any port of the host in ``?peer=HOST``), or the address
in ``?peer=HOST:PORT``, fixed before anything is heard. Every other address is foreign: its
datagrams are dropped, its connections refused, and the backend reports it to the link.

The pin moves only when the pinned peer has been silent for ``repin_s`` (``?repin=SECONDS``,
default ``DEFAULT_REPIN_S``; ``never`` keeps it), so a peer that restarts from a new port (a
restarted MAVProxy, a radio bridge that rebinds) is served again, while a stranger cannot take
the link from a peer that is talking. A pin given with its port never moves. A TCP client that
disconnects frees the pin (unless configured with its port): the next allowed client has it.
"""

from __future__ import annotations

import ipaddress
import math
from typing import Any, Final, Literal

from bridge.links.url import LinkUrl

Address = tuple[Any, ...]
#: ``pinned``: from the pin; ``new``: the first from a (newly) pinned peer; ``moved``: the pin
#: moved to this peer (``previous`` and ``silent_s`` say from whom); ``foreign``: drop it.
Verdict = Literal["pinned", "new", "moved", "foreign"]

#: Seconds of silence from the pinned peer after which another peer may take the pin.
DEFAULT_REPIN_S: Final = 5.0


def host_key(host: str) -> str:
    """A host in one spelling: IPv4-mapped IPv6 as IPv4, IPv6 compressed."""
    try:
        ip = ipaddress.ip_address(host.split("%")[0])
    except ValueError:
        return host
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        ip = ip.ipv4_mapped
    return str(ip)


def address_text(addr: Address) -> str:
    """``1.2.3.4:5`` or ``[::1]:5``."""
    host = host_key(str(addr[0]))
    return f"[{host}]:{addr[1]}" if ":" in host else f"{host}:{addr[1]}"


def _key(addr: Address) -> tuple[str, int]:
    return host_key(str(addr[0])), int(addr[1])


class PeerPin:
    """The pinned peer of one listener; ``admit(addr, now)`` judges each datagram or client."""

    def __init__(
        self, host: str | None = None, port: int | None = None, repin_s: float | None = None
    ) -> None:
        self.host = host_key(host) if host is not None else None
        self.port = port if host is not None else None
        self.fixed = self.port is not None
        self.repin_s = math.inf if self.fixed else DEFAULT_REPIN_S if repin_s is None else repin_s
        #: Where replies go (the address as the socket gave it); None until someone is pinned.
        self.address: Address | None = (host, port) if self.fixed else None
        self.previous: Address | None = None
        self.silent_s = 0.0
        self._last_s: float | None = None

    @classmethod
    def from_url(cls, url: LinkUrl) -> PeerPin:
        return cls(url.peer_host, url.peer_port, url.repin_s)

    def allowed(self, addr: Address) -> bool:
        """Whether the configured peer (if any) covers ``addr``."""
        host, port = _key(addr)
        return (self.host is None or host == self.host) and (self.port is None or port == self.port)

    def admit(self, addr: Address, now: float) -> Verdict:
        """Judge one datagram (or a new connection) from ``addr`` arriving at ``now``."""
        if self.address is not None and _key(addr) == _key(self.address):
            first = self._last_s is None
            self.address, self._last_s = addr, now
            return "new" if first else "pinned"
        if not self.allowed(addr):
            return "foreign"
        if self.address is None:
            self.address, self._last_s = addr, now
            return "new"
        last = self._last_s
        if last is not None and now - last >= self.repin_s:
            self.previous, self.silent_s = self.address, now - last
            self.address, self._last_s = addr, now
            return "moved"
        return "foreign"

    def heard(self, now: float) -> None:
        """The pinned peer sent something (TCP: bytes on the pinned connection)."""
        if self.address is not None:
            self._last_s = now

    def release(self) -> None:
        """The pinned peer is gone for good (its TCP connection closed): free the pin."""
        self._last_s = None
        if not self.fixed:
            self.address = None

    def describe(self) -> str:
        """Whom the listener is pinned to, for a "foreign" event's detail."""
        if self.address is not None:
            return address_text(self.address)
        return self.host or "nobody"
