"""Quitting with the helicopter flying, and the survey mid-flight, driven by keys over the demo
on the virtual clock: the quit question (hold hands the simulated helicopter to its autopilot's
hold before the app exits; cancel stays; disarmed quits at once), and the survey refused while
airborne or with a bucket on the hook, the platform never in survey mode."""

from __future__ import annotations

from typing import Any

import pytest
from console_run import run_console, until
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole
from gcs.console.screens.main import MainScreen
from gcs.console.screens.quit import QuitScreen
from gcs.console.screens.survey import SurveyScreen
from gcs.demo.run import DemoContext
from gcs.handover import GROUNDED
from protocol import Status

pytestmark = pytest.mark.timeout(120)


async def airborne(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int], phase: str) -> None:
    """Start the mission from the keyboard and await ``phase``."""
    mission = ctx.system.pilot.mission
    await until(ctx, app, lambda: mission.phase.value in ("idle", "preflight"))
    await keys.press("m")
    await keys.press("y")
    await until(ctx, app, lambda: mission.phase.value == phase)


def test_q_in_flight_asks_cancel_stays_and_hold_hands_the_helicopter_to_its_autopilot() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        sim = ctx.system.vehicle
        await airborne(ctx, app, keys, "transit")
        await keys.press("ctrl+q")  # Textual's own quit key asks the same
        await keys.pause()
        seen["asked"] = isinstance(app.screen, QuitScreen)
        await keys.press("c")  # cancel: the console stays, the mission flies on
        await keys.pause()
        seen["cancelled"] = (app.is_running, isinstance(app.screen, MainScreen))
        seen["mode_before"] = sim.mode_name
        await keys.press("q")
        await keys.pause()
        seen["asked_again"] = isinstance(app.screen, QuitScreen)
        await keys.press("h")
        await until(ctx, app, lambda: not app.is_running, 10)
        seen["sim_mode"], seen["behaviour"] = sim.mode_name, sim.flight.behaviour
        seen["armed"] = sim.flight.armed
        seen["farewell"] = app.farewell
        seen["handed_over"] = ctx.system.pilot.handed_over

    run_console(script)
    assert seen["asked"] and seen["asked_again"]
    assert seen["cancelled"] == (True, True) and seen["mode_before"] == "GUIDED"
    assert (seen["sim_mode"], seen["behaviour"], seen["armed"]) == ("BRAKE", "hold", True)
    assert seen["handed_over"] == "hold"
    assert seen["farewell"] == "hold: the helicopter reports BRAKE"


def test_q_with_the_helicopter_disarmed_quits_at_once() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        await until(ctx, app, lambda: ctx.system.vehicle.gps_ready(ctx.system.station.now()))
        seen["armed"] = ctx.system.vehicle.flight.armed
        await keys.press("q")
        await until(ctx, app, lambda: not app.is_running, 2)
        seen["farewell"] = app.farewell

    run_console(script)
    assert seen == {"armed": False, "farewell": ""}


def test_survey_refused_in_flight_and_with_a_bucket_on_the_hook_platform_never_in_survey_mode() -> (
    None
):
    seen: dict[str, Any] = {"survey_mode": 0, "status": 0}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        pilot = ctx.system.pilot
        sv = app.backend.survey  # type: ignore[attr-defined]

        def watch(msg: object, t: float) -> None:
            if isinstance(msg, Status):
                seen["status"] += 1
                seen["survey_mode"] += msg.survey_mode

        app.backend.add_listener(watch)  # type: ignore[attr-defined]
        await airborne(ctx, app, keys, "climb_out")
        await keys.press("s")
        await keys.pause()
        seen["climb_out"] = (app.last_result, isinstance(app.screen, SurveyScreen))
        # The backend refuses any caller, not only the screen.
        seen["still"] = sv.workflow.confirm_still()
        seen["message"] = sv.workflow.message
        await until(ctx, app, lambda: pilot.snapshot().carrying)
        await keys.press("s")
        await keys.pause()
        seen["carrying"] = (app.last_result, isinstance(app.screen, SurveyScreen))
        seen["phase"] = pilot.mission.phase
        t_end = ctx.system.station.now() + 5.0  # STATUS at 1 Hz: a few more of them
        await until(ctx, app, lambda: ctx.system.station.now() >= t_end)
        seen["platform_survey_mode"] = ctx.system.platform.sim.controller.survey_mode

    run_console(script)
    assert seen["climb_out"] == ("survey refused: the helicopter is airborne (climb_out)", False)
    assert seen["still"] is False and seen["message"].startswith("Survey refused: the helicopter")
    refused, opened = seen["carrying"]
    assert not opened and seen["phase"] not in GROUNDED
    assert refused.startswith("survey refused: the helicopter is airborne (")
    assert refused.endswith("; bucket 1 is on the hook")
    assert seen["status"] > 20 and seen["survey_mode"] == 0
    assert seen["platform_survey_mode"] is False


def test_sigterm_in_flight_lands_the_helicopter_without_asking() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        await airborne(ctx, app, keys, "transit")
        app.signalled("land")  # what the command's SIGTERM handler calls
        await until(ctx, app, lambda: not app.is_running, 10)
        seen["sim"] = (ctx.system.vehicle.mode_name, ctx.system.vehicle.flight.behaviour)
        seen["farewell"] = app.farewell

    run_console(script)
    assert seen == {"sim": ("LAND", "land"), "farewell": "land: the helicopter reports LAND"}
