"""The console driven by keys (Textual's run_test and Pilot) over the demo's station, fed by
both simulators on the virtual clock: the mission controls with their confirmations, a cut
platform link in the link panel, resizing."""

from __future__ import annotations

import io
from typing import Any

import pytest
from console_run import run_console, until
from rich.console import Console
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole
from gcs.console.widgets.link_panel import link_table
from gcs.demo.run import DemoContext

pytestmark = pytest.mark.timeout(120)


def test_mission_start_pause_resume_abort_from_the_keyboard_each_confirmed() -> None:
    phases: dict[str, str] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        pilot = ctx.system.pilot

        def phase() -> str:
            return str(pilot.mission.phase.value)

        def operator() -> list[str]:
            return [r.name for r in pilot.records if r.kind == "operator"]

        await until(ctx, app, lambda: pilot.snapshot().phase in ("idle", "preflight"))
        await keys.press("m")
        await keys.press("n")  # asked first; answered no: nothing moves
        phases["declined"] = phase()
        phases["operator_after_no"] = ",".join(operator())
        await keys.press("m")
        await keys.press("y")
        await until(ctx, app, lambda: phase() == "transit")
        await keys.press("p")  # holding does not move the helicopter: no question
        await until(ctx, app, lambda: phase() == "hold")
        phases["paused"] = phase()
        await keys.press("r")
        await keys.press("y")
        await until(ctx, app, lambda: phase() != "hold")
        phases["resumed"] = phase()
        await keys.press("a")
        await keys.press("y")
        await until(ctx, app, lambda: phase() in ("returning", "landing", "done"))
        phases["aborted"] = phase()
        phases["operator"] = ",".join(operator())
        phases["log"] = " ".join(app.backend.view().events)

    run_console(script)
    assert phases["declined"] in ("idle", "preflight") and phases["operator_after_no"] == ""
    assert phases["paused"] == "hold" and phases["resumed"] != "hold"
    assert phases["aborted"] in ("returning", "landing", "done")
    assert phases["operator"].split(",")[:1] == ["start"]
    assert "operator: Abort: return home and land" in phases["log"]


def test_a_cut_platform_link_turns_its_age_red_and_resizing_never_crashes() -> None:
    seen: dict[str, Any] = {}

    def age_cell(app: DeckhandConsole) -> tuple[str, str]:
        table = link_table(app.backend.view())
        cell = table.columns[-1]._cells[0]  # the platform row's age
        Console(width=120, file=io.StringIO()).print(table)  # it renders
        return str(cell), str(getattr(cell, "style", ""))

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        await until(ctx, app, lambda: app.backend.view().platform.age_s is not None)
        seen["before"] = age_cell(app)
        ctx.system.cut_platform_link()
        await until(ctx, app, lambda: (app.backend.view().links[0].age_s or 0.0) > 2.0)
        seen["after"] = age_cell(app)
        for size in ((80, 24), (160, 48), (60, 20), (40, 12), (120, 40)):
            await keys.resize_terminal(*size)
            await keys.pause()
            app.tick()
            seen[f"size {size}"] = app.size
        ctx.system.cut_platform_link(False)
        await until(ctx, app, lambda: (app.backend.view().links[0].age_s or 9.0) < 1.0)
        seen["restored"] = age_cell(app)

    run_console(script)
    assert seen["before"][1] == "green" and seen["after"][1] == "bold red"
    assert seen["restored"][1] == "green"
    assert tuple(seen["size (60, 20)"]) == (60, 20)
