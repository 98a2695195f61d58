"""Alarms as states: raised once, cleared once, each with its cause.

An alarm that describes a condition (targets stale, the platform's GPS degraded, the mission
stalled...) is *held*: ``AlarmSet.hold`` raises it the first time (a ``Record`` of kind
``alarm``) and only updates its cause while it stays active; ``AlarmSet.clear`` ends it (one
``cleared`` record, naming the alarm). An alarm about a moment (a grab failed, a bucket
skipped) is *momentary*: one ``alarm`` record, never active. Either way one alarm is one
episode, and the mission's report counts episodes (``MissionReport.alarms``), so a condition
that lasts ten minutes is one alarm, not one per frame or per tick.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from bridge.mission.commands import Record


@dataclass(frozen=True, slots=True)
class ActiveAlarm:
    """A held alarm: its name, its cause (kept current) and when it was raised."""

    name: str
    detail: str
    since_s: float

    def line(self) -> str:
        return f"{self.name}: {self.detail}" if self.detail else self.name


@dataclass(slots=True)
class AlarmSet:
    """The active alarms by name, and the episodes counted by name."""

    active: dict[str, ActiveAlarm] = field(default_factory=dict)
    episodes: dict[str, int] = field(default_factory=dict)

    @property
    def total(self) -> int:
        """Alarm episodes so far, held and momentary."""
        return sum(self.episodes.values())

    def hold(self, now: float, name: str, detail: str = "") -> Record | None:
        """Raise ``name`` (its record) unless active; while active only its cause changes."""
        held = self.active.get(name)
        self.active[name] = ActiveAlarm(name, detail, now if held is None else held.since_s)
        if held is not None:
            return None
        self._count(name)
        return Record(now, "alarm", name, detail)

    def clear(self, now: float, name: str, detail: str = "") -> Record | None:
        """End ``name`` (its ``cleared`` record); nothing when it is not active."""
        if self.active.pop(name, None) is None:
            return None
        return Record(now, "cleared", name, detail)

    def moment(self, now: float, name: str, detail: str = "") -> Record:
        """A momentary alarm: one episode, never active."""
        self._count(name)
        return Record(now, "alarm", name, detail)

    def lines(self) -> tuple[str, ...]:
        """The active alarms, oldest first, as the console shows them."""
        return tuple(a.line() for a in sorted(self.active.values(), key=lambda a: a.since_s))

    def _count(self, name: str) -> None:
        self.episodes[name] = self.episodes.get(name, 0) + 1
