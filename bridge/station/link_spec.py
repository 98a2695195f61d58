"""What a station link is, without importing the runtime: a name, a URL, a role, a baud.

The one ``LinkSpec``: the station opens it, the configuration's ``[[links]]`` tables are it,
and the recorder stores it as a session's link (``gcs.storage.sessions``: name, role, URL;
read back with ``baud`` None). Kept apart (importing nothing) so the configuration, the
command line and storage can name links cheaply.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal

#: ``platform``: the platform protocol's Decoder; ``vehicle``: MAVLink (pymavlink dialect)
#: and the vehicle state; ``raw``: bytes recorded, nothing decoded; ``endpoint``: another
#: ground station's MAVLink (decoded and recorded, never trusted: ``bridge.router``).
Role = Literal["platform", "vehicle", "raw", "endpoint"]
ROLES: Final[tuple[Role, ...]] = ("platform", "vehicle", "raw", "endpoint")


@dataclass(frozen=True, slots=True)
class LinkSpec:
    """A link the station opens: a unique name, a URL, a role, a baud for bare devices."""

    name: str  # unique; rows, sessions and replay --out NAME=URL use it
    url: str  # serial:DEVICE:BAUD or a bare device, udp:, udpout:, tcp:, tcpin: (bridge.links.url)
    #: platform: the platform protocol; vehicle: MAVLink; raw: bytes recorded only; endpoint:
    #: another ground station (the router)
    role: Role
    baud: int | None = None  # for a bare serial device given without one (57600 then)
