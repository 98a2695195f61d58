"""What a link tells its owner besides data: up, down, reconnecting, errors, peers.

``LinkEvent`` is also the station's event type for link changes (one type, stamped once).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

#: ``up``: open (again); ``down``: lost, with the reason; ``reconnecting``: a retry is
#: scheduled (detail says when); ``error``: a failed open or a send/receive error;
#: ``peer_up``/``peer_down``: a client of a TCP server came or went, or a UDP listener pinned
#: a peer (the first heard, or a new one after the pinned peer's silence). The station adds
#: ``silent`` (no bytes for its ``silence_s``) and ``active`` (bytes again), which is how a gap
#: shows on a UDP link; both carry ``gap_s``, the seconds without bytes so far (``silent``) or
#: in all (``active``).
#: Untrusted input that was checked and refused: ``invalid`` (a message whose CRC is good but
#: whose values are not: non-finite, out of the spec's range) and ``foreign`` (bytes from a
#: peer or a system other than the pinned one). The pilot raises these as alarms.
LinkEventKind = Literal[
    "up",
    "down",
    "reconnecting",
    "error",
    "peer_up",
    "peer_down",
    "silent",
    "active",
    "invalid",
    "foreign",
]
#: The link events that are alarms for whoever flies the helicopter.
ALARM_KINDS: frozenset[str] = frozenset({"invalid", "foreign"})


@dataclass(frozen=True, slots=True)
class LinkEvent:
    """A change of a link's state at loop time ``t``; ``detail`` is one line.

    ``gap_s`` is set on ``silent`` and ``active`` only: seconds without bytes on the link.
    """

    link: str
    t: float
    kind: LinkEventKind
    detail: str = ""
    gap_s: float | None = None


class LinkOpenError(OSError):
    """A link that cannot be opened at all (port in use, bad host, missing device).

    The message is one line naming the link and the cause, fit to print as it is.
    """


#: ``on_data(data, now)``: bytes as they arrived, with the loop time they arrived at.
DataCallback = Callable[[bytes, float], None]
EventCallback = Callable[[LinkEvent], None]


def describe(exc: BaseException) -> str:
    """A one-line description of an I/O error, without a traceback."""
    if isinstance(exc, OSError) and exc.strerror:
        text = exc.strerror
        if exc.filename:
            text = f"{text}: {exc.filename}"
        return text
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return text
