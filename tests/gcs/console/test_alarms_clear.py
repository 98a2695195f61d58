"""Alarms that clear: the mission panel shows ``ALARM targets missing`` while the platform link
is cut over a leg, and drops it when the targets are fresh again (the demo's console over both
simulators, on the virtual clock, driven by keys)."""

from __future__ import annotations

import io
import re
from typing import Any

import pytest
from console_run import run_console, until
from rich.console import Console
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole
from gcs.console.tables import mission_table
from gcs.console.widgets.panels import MissionPanel
from gcs.demo.run import DemoContext

pytestmark = pytest.mark.timeout(180)


def panel_text(app: DeckhandConsole) -> str:
    """The mission panel as drawn on the screen (its last drawn table)."""
    panel = app.main.query_one(MissionPanel)
    console = Console(width=60, record=True, file=io.StringIO())
    console.print(panel.content)
    return console.export_text()


def test_an_alarm_leaves_the_panel_when_its_condition_clears() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        pilot = ctx.system.pilot

        def events() -> str:
            return "\n".join(app.backend.events)

        await keys.press("m")
        await keys.press("y")
        await until(ctx, app, lambda: pilot.mission.phase.value in ("align", "descend"))
        ctx.system.cut_platform_link()
        # label and alarm on one row (the label column stays 8 wide: a long alarm wraps)
        shown = re.compile(r"ALARM +targets missing")
        await until(ctx, app, lambda: shown.search(panel_text(app)) is not None, 60)
        await keys.pause()
        seen["during"] = panel_text(app)
        ctx.system.cut_platform_link(False)
        await until(ctx, app, lambda: "targets fresh again" in events(), 60)
        for _ in range(3):  # a few frames after the clearing
            app.tick()
            await keys.pause()
        seen["after"] = panel_text(app)
        seen["active"] = pilot.snapshot().alarms
        seen["events"] = events()

    run_console(script)
    assert "ALARM" in seen["during"] and "targets missing" in seen["during"]
    assert "mission cleared targets missing" in seen["events"]
    assert seen["active"] == ()
    assert "ALARM" not in seen["after"] and "targets missing" not in seen["after"]


def test_the_panel_table_has_no_alarm_row_for_no_alarm() -> None:
    from gcs.console.views import ConsoleView, MissionView

    console = Console(width=60, record=True, file=io.StringIO())
    console.print(mission_table(ConsoleView(mission=MissionView(phase="align"))))
    assert "ALARM" not in console.export_text()
