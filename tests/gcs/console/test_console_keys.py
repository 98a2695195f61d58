"""The console driven by keys (Textual's run_test and Pilot) over the demo's station, fed by
both simulators on the virtual clock: the survey to an ACKed upload, the mission controls
with their confirmations, a cut platform link in the link panel, resizing."""

from __future__ import annotations

import asyncio
import io
import math
import statistics
from collections import deque
from collections.abc import Callable
from typing import Any

import pytest
from demo_helpers import run_virtual
from rich.console import Console
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole, make_app
from gcs.console.widgets.link_panel import link_table
from gcs.demo_console import demo_backend
from gcs.demo_run import DemoContext, DemoRun
from gcs.demo_system import DemoOptions
from protocol import Status, Targets

pytestmark = pytest.mark.timeout(120)


async def until(
    ctx: DemoContext, app: DeckhandConsole, cond: Callable[[], bool], max_s: float = 400.0
) -> None:
    """Await ``cond`` on the run's clock, drawing a frame every half second of it (Textual's
    own timers run on real time, so the test ticks the console itself)."""
    loop = asyncio.get_running_loop()
    end, next_tick = loop.time() + max_s, float("-inf")
    while not cond():
        if loop.time() >= next_tick:
            app.tick()
            next_tick = loop.time() + 0.5
        if loop.time() > end:
            raise AssertionError(f"condition not met within {max_s} s of loop time")
        await asyncio.sleep(0.05)


def apart_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Metres between two nearby latitude/longitude points."""
    north = (a[0] - b[0]) * 111_320.0
    return math.hypot(north, (a[1] - b[1]) * 111_320.0 * math.cos(math.radians(a[0])))


def run_console(script: Callable[[DemoContext, DeckhandConsole, Pilot[int]], Any]) -> None:
    """Run ``script(ctx, app, keys)`` in the console over the demo (mission not started)."""

    async def console(ctx: DemoContext) -> None:
        backend = demo_backend(ctx)
        backend.start()
        app = make_app(backend)
        try:
            async with app.run_test(size=(120, 40)) as keys:
                await script(ctx, app, keys)
        except BaseException as e:  # the run ends with the console: keep why
            failures.append(e)
        await backend.stop()

    failures: list[BaseException] = []
    report = run_virtual(DemoOptions(), DemoRun(console=console, autostart=False, duration_s=900))
    if failures:
        raise failures[0]
    assert report["ended"] == "console"


def test_survey_by_keys_is_uploaded_acked_and_the_platform_computes_the_true_points() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        sim = ctx.system.platform.sim
        sv = app.backend.survey  # type: ignore[attr-defined]
        wf = sv.workflow
        new_id = wf.survey_id

        truth: deque[tuple[tuple[float, float], ...]] = deque(maxlen=40)  # the last 2 s

        def watch(msg: object, t: float) -> None:
            truth.append(sim.point_positions())
            if isinstance(msg, Status):
                seen["status_id"] = msg.survey_id
            if isinstance(msg, Targets) and seen.get("status_id") == new_id and wf.step == "done":
                # The frame tells where the points were at its fix, a little while ago.
                worst = min(max(map(apart_m, msg.points, then)) for then in truth)
                seen.setdefault("errors", []).append(worst)

        app.backend.add_listener(watch)  # type: ignore[attr-defined]
        await keys.press("s")
        await until(ctx, app, wf.platform_still)
        await keys.press("enter")  # the platform is still
        for _ in range(9):  # the reference, then the eight points
            await keys.press("enter")
            await until(ctx, app, lambda: wf.current is None)
        assert wf.step == "review" and wf.offsets is not None
        await keys.press("w")
        await keys.press("u")
        await until(ctx, app, lambda: wf.step == "done")
        await until(ctx, app, lambda: len(seen.get("errors", ())) >= 40)
        survey = ctx.system.pilot.survey
        assert survey is not None
        seen["offsets"] = survey.offsets
        seen["true_offsets"] = ctx.system.platform_cfg.geometry.survey_offsets()
        seen["saved"] = sv.saved_version
        seen["bias_deg"] = ctx.system.platform_cfg.ins_bias_deg
        await keys.press("escape")

    run_console(script)
    assert seen["status_id"] == 2 and seen["saved"] is None  # no database in this run
    # What matters on the deck: the points the platform computes from the uploaded offsets
    # (with its own biased INS heading) against the simulator's true points at the frame's
    # fix (the best match among the last 2 s of truth, sampled at 20 Hz: at 2 m/s that match
    # alone is off by up to 2.5 cm, hence 3 cm here).
    errors = seen["errors"]
    assert statistics.median(errors) < 0.03, f"median {statistics.median(errors):.3f} m"
    # The offsets are measured in the body frame of the INS's heading, which is biased by
    # ins_bias_deg (0.15 deg: 1.6 cm at 6 m); with the true offsets turned by that bias the
    # literal check holds within 2 cm at RTK-grade noise.
    bias = math.radians(seen["bias_deg"])
    expected = [
        (f * math.cos(bias) + r * math.sin(bias), -f * math.sin(bias) + r * math.cos(bias))
        for f, r in seen["true_offsets"]
    ]
    worst_offset_m = max(
        math.hypot(f - tf, r - tr)
        for (f, r), (tf, tr) in zip(seen["offsets"], expected, strict=True)
    )
    assert worst_offset_m < 0.02, f"worst offset {worst_offset_m:.3f} m"
    unturned_m = max(
        math.hypot(f - tf, r - tr)
        for (f, r), (tf, tr) in zip(seen["offsets"], seen["true_offsets"], strict=True)
    )
    assert worst_offset_m < unturned_m  # the bias is really there, and turned the right way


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
