"""The console stays open when the mission ends: after the finish and after abort-and-land it
shows the mission summary (the report's figures, the whole event log) and quits only on the
operator's ``q``; the report goes into the session (the demo's console over both simulators
on the virtual clock, driven by keys)."""

from __future__ import annotations

import io
import json
import sqlite3
from pathlib import Path
from typing import Any

import pytest
from console_run import run_console, until
from rich.console import Console
from textual.pilot import Pilot
from textual.widgets import RichLog, Static

from gcs.console.app import DeckhandConsole
from gcs.console.screens.main import MainScreen
from gcs.console.screens.summary import SummaryScreen
from gcs.console.summary import summary_table
from gcs.demo.run import DemoContext, DemoRun
from gcs.storage.db import open_database

pytestmark = pytest.mark.timeout(300)


def text_of(renderable: Any, width: int = 100) -> str:
    console = Console(width=width, record=True, file=io.StringIO())
    console.print(renderable)
    return console.export_text()


async def summary_seen(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> dict[str, Any]:
    """Await the mission's end; what the console shows a while after it, then quit with q."""
    pilot = ctx.system.pilot
    await until(ctx, app, lambda: pilot.snapshot().finished, 900)
    t_end = ctx.system.station.now()
    await until(ctx, app, lambda: ctx.system.station.now() >= t_end + 30.0, 60)  # it stays
    await keys.pause()
    seen: dict[str, Any] = {
        "running": app.is_running,
        "on_summary": isinstance(app.screen, SummaryScreen),
    }
    screen = app.screen
    seen["figures"] = text_of(screen.query_one("#summary-figures", Static).content)
    seen["log_lines"] = len(screen.query_one(RichLog).lines)
    seen["events_total"] = app.backend.view().events_total
    seen["report"] = ctx.report
    await keys.press("escape")  # back to the map, and the summary again
    seen["main_after_esc"] = isinstance(app.screen, MainScreen)
    await keys.press("e")
    seen["summary_again"] = isinstance(app.screen, SummaryScreen)
    await keys.press("q")
    await until(ctx, app, lambda: not app.is_running, 10)
    return seen


def test_after_the_finish_the_console_stays_on_the_summary_until_q(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'd.sqlite'}"
    engine = open_database(url)
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        seen.update(await summary_seen(ctx, app, keys))

    try:
        report = run_console(script, DemoRun(engine=engine, db_url=url), ended="finished")
    finally:
        engine.dispose()
    assert seen["running"] and seen["on_summary"]
    assert report["buckets_delivered"] == 4 and seen["report"] == report
    figures = seen["figures"]
    assert "4/4 delivered" in figures and "phase done" in figures
    assert f"grabs {report['grab_attempts']}" in figures
    mins, secs = divmod(round(report["mission_time_s"]), 60)
    assert f"{mins}:{secs:02d} ({report['mission_time_s']:.1f} s)" in figures
    assert f"rms {report['tracking_error_m']['rms']:.3f} m" in figures
    assert f"received {report['platform_link']['received']}" in figures
    # the whole event log, not the main screen's last lines (wrapped lines count more)
    assert seen["log_lines"] >= seen["events_total"] > 50
    assert seen["main_after_esc"] and seen["summary_again"]
    with sqlite3.connect(tmp_path / "d.sqlite") as db:
        rows = db.execute("select detail from events where kind = 'mission.report'").fetchall()
    assert len(rows) == 1 and json.loads(rows[0][0])["buckets_delivered"] == 4


def test_after_abort_and_land_the_console_stays_on_the_summary_until_q() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        mission = ctx.system.pilot.mission
        await until(ctx, app, lambda: mission.phase.value == "transit", 300)
        await keys.press("a")
        await keys.press("y")
        seen.update(await summary_seen(ctx, app, keys))

    report = run_console(script, DemoRun(), ended="finished")
    assert seen["running"] and seen["on_summary"]
    assert report["buckets_delivered"] < 4 and report["phase"] == "done"
    assert f"{report['buckets_delivered']}/4 delivered" in seen["figures"]
    assert "operator" not in seen["figures"]  # figures, not the log


def test_the_summary_table_leaves_out_what_a_report_lacks_and_cuts_nothing() -> None:
    report = {"buckets_delivered": 2, "complete": False, "phase": "done", "mission_time_s": 75.4,
              "grab_attempts": 3, "place_attempts": 2, "realigns": 1, "alarms": 1,
              "alarm_episodes_by_name": {"targets missing": 1},
              "alarms_active": ["targets missing: 5.0 s: land"]}  # fmt: skip
    shown = text_of(summary_table(report), width=40)
    assert "2/4 delivered" in shown and "1:15 (75.4 s)" in shown
    assert "tracking" not in shown and "platform" not in shown
    assert "ACTIVE" in shown and "targets missing: 5.0 s: land" in shown.replace("\n", "")
    assert "…" not in shown
