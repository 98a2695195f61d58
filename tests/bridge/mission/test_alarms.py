"""The alarm set: a held alarm is raised once and cleared once; a momentary one is an episode."""

from __future__ import annotations

from bridge.mission.alarms import AlarmSet


def test_a_held_alarm_is_raised_once_and_cleared_once() -> None:
    alarms = AlarmSet()
    first = alarms.hold(1.0, "targets stale", "0.6 s old")
    assert first is not None and (first.kind, first.name, first.detail) == (
        "alarm",
        "targets stale",
        "0.6 s old",
    )
    assert alarms.hold(1.1, "targets stale", "0.7 s old") is None  # de-duplicated
    assert alarms.lines() == ("targets stale: 0.7 s old",)  # its cause kept current
    cleared = alarms.clear(2.0, "targets stale", "fresh again")
    assert cleared is not None and (cleared.kind, cleared.time_s) == ("cleared", 2.0)
    assert alarms.clear(2.1, "targets stale") is None
    assert alarms.active == {} and alarms.episodes == {"targets stale": 1}


def test_momentary_alarms_count_but_are_never_active() -> None:
    alarms = AlarmSet()
    alarms.hold(0.0, "geofence", "clamped")
    rec = alarms.moment(1.0, "grab failed", "try 1")
    assert rec.kind == "alarm" and alarms.lines() == ("geofence: clamped",)
    alarms.moment(2.0, "grab failed", "try 2")
    assert alarms.episodes == {"geofence": 1, "grab failed": 2} and alarms.total == 3


def test_active_alarms_are_listed_oldest_first() -> None:
    alarms = AlarmSet()
    alarms.hold(5.0, "b")
    alarms.hold(1.0, "a", "why")
    assert alarms.lines() == ("a: why", "b")
