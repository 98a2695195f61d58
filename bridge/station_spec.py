"""What a station link is, without importing the runtime: a name, a URL, a role, a baud.

Kept apart so the configuration and the command line can name links cheaply.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal

from bridge.links.url import LinkUrl

#: ``platform``: the platform protocol's Decoder; ``vehicle``: MAVLink (pymavlink dialect)
#: and the vehicle state; ``raw``: bytes recorded, nothing decoded.
Role = Literal["platform", "vehicle", "raw"]
ROLES: Final[tuple[Role, ...]] = ("platform", "vehicle", "raw")


@dataclass(frozen=True, slots=True)
class LinkSpec:
    """A link the station opens: a unique name, a URL, a role, a baud for bare devices."""

    name: str
    url: str | LinkUrl
    role: Role
    baud: int | None = None
