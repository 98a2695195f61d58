"""Alarms for refused input on a link (``invalid`` values, ``foreign`` traffic), rate-limited.

A flood of forged frames is counted in full by the station; the pilot raises at most one alarm
per link and kind a second (``LINK_ALARM_PERIOD_S``), saying how many it stands for.
"""

from __future__ import annotations

from typing import Final

from bridge.links.events import LinkEvent
from bridge.mission import Record

#: A link's refused-input alarm (``invalid``, ``foreign``) is raised at most this often.
LINK_ALARM_PERIOD_S: Final = 1.0


class LinkAlarms:
    """Turns a link's ``invalid`` and ``foreign`` events into at most one alarm a second each."""

    def __init__(self) -> None:
        self._last_s: dict[tuple[str, str], float] = {}
        self._held: dict[tuple[str, str], int] = {}

    def alarm(self, event: LinkEvent) -> Record | None:
        """The alarm for ``event``, or None while the last one for its link and kind is recent."""
        key = (event.link, event.kind)
        held = self._held.get(key, 0)
        if event.t - self._last_s.get(key, float("-inf")) < LINK_ALARM_PERIOD_S:
            self._held[key] = held + 1
            return None
        self._last_s[key] = event.t
        self._held[key] = 0
        more = f" (and {held} more since the last alarm)" if held else ""
        name = "invalid values" if event.kind == "invalid" else "foreign traffic"
        return Record(event.t, "alarm", name, f"{event.link}: {event.detail}{more}")
