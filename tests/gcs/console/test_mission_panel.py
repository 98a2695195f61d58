"""The mission panel: what the mission waits for, and the active alarms (a cleared one goes)."""

from __future__ import annotations

from rich.console import Console

from bridge.mission.alarms import AlarmSet
from gcs.console.tables import mission_table
from gcs.console.views import ConsoleView, MissionView


def _text(view: MissionView) -> str:
    console = Console(width=80, record=True)
    console.print(mission_table(ConsoleView(mission=view)))
    return console.export_text()


def test_the_panel_shows_the_active_alarms_and_a_cleared_one_goes() -> None:
    alarms = AlarmSet()
    alarms.hold(1.0, "targets missing", "5.1 s: hold")
    shown = _text(MissionView(phase="hold", alarms=alarms.lines()))
    assert "ALARM" in shown and "targets missing: 5.1 s: hold" in shown
    alarms.clear(2.0, "targets missing", "targets fresh again")
    assert "ALARM" not in _text(MissionView(phase="hold", alarms=alarms.lines()))


def test_the_panel_says_what_the_mission_waits_for_and_counts_the_alarms_not_shown() -> None:
    view = MissionView(
        phase="transit", waiting_for="capture within 1.5 m (now 7.2 m)", alarms=("a", "b", "c")
    )
    shown = _text(view)
    assert "capture within 1.5 m (now 7.2 m)" in shown
    assert shown.count("ALARM") == 2 and "+1 more alarms" in shown
    assert " b" in shown and " c" in shown
