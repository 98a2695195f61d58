"""The autopilot's own words in the pilot's records: its STATUSTEXT and its refusals.

A real autopilot explains itself in STATUSTEXT, and the explanation is the part an operator
needs: PX4 refuses a switch to OFFBOARD with COMMAND_ACK result 1 (TEMPORARILY_REJECTED) and
says why in a STATUSTEXT of severity CRITICAL ("Switching to Offboard is currently not
available"); its pre-arm checks fail as "Preflight Fail: heading estimate not stable"
(measured on PX4 SITL, docs/simulation.md). ``VehicleWords.records(events, now)`` turns the
mission events of one step into records, on either backend (the pymavlink path's STATUSTEXT and
COMMAND_ACK, or MAVSDK's text and failed actions arrive as the same ``VehicleText`` and
``CommandAck``):

- a STATUSTEXT's 50 characters are a chunk when they are all used: PX4 sends a longer text in
  several (MAVLink's ``id`` and ``chunk_seq``, which the vehicle state does not keep), so a
  full text waits up to ``CHUNK_S`` for its continuation, of the same severity ("Arming denied:
  Resolve system health failures firs" + "t");
- a ``VehicleText`` of severity WARNING or worse is an ``alarm`` named ``vehicle`` with the
  vehicle's text verbatim, anything milder a note; the same text again within ``REPEAT_S`` is
  not recorded twice (PX4 and ArduPilot repeat their pre-arm failures);
- a refused ``CommandAck`` is an alarm ``vehicle refused`` naming the command and the MAVLink
  result (``arm: MAV_RESULT 1 (TEMPORARILY_REJECTED)``) or MAVSDK's error, beside the
  mission's own note (``arm refused``), which says what the mission does about it.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission.commands import Record, RecordKind
from bridge.mission.events import CommandAck, Event, VehicleText

ALARM_SEVERITY: Final = mavlink.MAV_SEVERITY_WARNING
REPEAT_S: Final = 10.0
CHUNK_S: Final = 1.0
CHUNK_CHARS: Final = 50  # STATUSTEXT's text field
_RESULT: Final = re.compile(r"MAV_RESULT (\d+)")


def result_named(detail: str) -> str:
    """``MAV_RESULT 1`` -> ``MAV_RESULT 1 (TEMPORARILY_REJECTED)``; other text unchanged."""

    def name(m: re.Match[str]) -> str:
        entry = mavlink.enums["MAV_RESULT"].get(int(m.group(1)))
        return m.group(0) if entry is None else f"{m.group(0)} ({entry.name[11:]})"

    return _RESULT.sub(name, detail)


class VehicleWords:
    """Remembers what the vehicle said lately, so that a repeated text is one record."""

    def __init__(self) -> None:
        self._said: dict[str, float] = {}
        self._chunk: tuple[str, int, float] | None = None  # a full text, its severity, when

    def records(self, events: Iterable[Event], now: float) -> list[Record]:
        out: list[Record] = []
        for ev in events:
            if isinstance(ev, VehicleText):
                out += self._text(ev, now)
            elif isinstance(ev, CommandAck) and not ev.accepted:
                detail = f"{ev.command}: {result_named(ev.detail)}"
                out.append(Record(now, "alarm", "vehicle refused", detail))
        return out

    def _text(self, ev: VehicleText, now: float) -> list[Record]:
        out: list[Record] = []
        text, chunk = ev.text, self._chunk
        self._chunk = None
        if chunk is not None:
            head, severity, at = chunk
            if severity == ev.severity and now - at <= CHUNK_S:
                text = head + text
            else:
                out += self._said_once(head, severity, now)
        if len(ev.text) == CHUNK_CHARS:  # longer: put together already (MAVSDK does)
            self._chunk = (text, ev.severity, now)
            return out
        return out + self._said_once(text, ev.severity, now)

    def _said_once(self, text: str, severity: int, now: float) -> list[Record]:
        text = text.strip()
        last = self._said.get(text)
        if not text or (last is not None and now - last < REPEAT_S):
            return []
        self._said = {t: s for t, s in self._said.items() if now - s < REPEAT_S}
        self._said[text] = now
        kind: RecordKind = "alarm" if severity <= ALARM_SEVERITY else "info"
        return [Record(now, kind, "vehicle", text)]
