"""The demo's console side: the survey backend on the live system, and the Textual console
over the running demo (keys for pause, resume, the survey screen refused in flight)."""

from __future__ import annotations

import asyncio
import math
import sqlite3
from pathlib import Path

import pytest
from demo_helpers import run_virtual, wait_for

from gcs.demo.console import demo_backend, mission_view
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from gcs.storage.db import open_database

pytestmark = pytest.mark.timeout(90)


async def survey_by_hand(ctx: DemoContext) -> None:
    """What the operator does on the survey screen, step by step, without the screen."""
    backend = demo_backend(ctx)
    backend.start()
    sv = backend.survey  # type: ignore[attr-defined]
    wf = sv.workflow

    async def pumped(cond: object) -> None:
        async def step() -> None:
            while not cond():  # type: ignore[operator]
                sv.pump()
                await asyncio.sleep(0.1)

        await asyncio.wait_for(step(), timeout=200)

    await pumped(wf.platform_still)
    assert ctx.system.platform.sim.standing_still
    assert wf.confirm_still()
    for _ in range(9):
        assert wf.start_mark(sv.now())
        await pumped(lambda: wf.current is None)
    assert wf.step == "review" and wf.offsets is not None
    assert "version 1" in sv.save()
    assert "version 2" in sv.save()
    assert wf.start_upload(sv.now()) == []
    await pumped(lambda: wf.step == "done")
    sv.pump()
    await backend.stop()


def test_survey_backend_saves_uploads_and_the_pilot_flies_the_new_survey(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 's.sqlite'}"
    engine = open_database(url)
    done: dict[str, object] = {}

    async def script(ctx: DemoContext) -> None:
        await survey_by_hand(ctx)
        done["ctx"] = ctx

    try:
        run_virtual(
            DemoOptions(),
            DemoRun(engine=engine, db_url=url, autostart=False, script=script,
                    until=lambda c: "ctx" in done),
        )  # fmt: skip
    finally:
        engine.dispose()
    ctx = done["ctx"]
    assert isinstance(ctx, DemoContext)
    system = ctx.system
    pilot_survey = system.pilot.survey
    assert pilot_survey is not None and pilot_survey.survey_id == 2
    assert system.platform.sim.controller.survey_id == 2
    assert system.platform.sim.motion_enabled  # let go once the platform uses the survey
    true = system.platform_cfg.geometry.survey_offsets()
    worst = max(math.hypot(f - tf, r - tr) for (f, r), (tf, tr) in
                zip(pilot_survey.offsets, true, strict=True))  # fmt: skip
    # RTK noise plus the INS heading bias (0.15 deg, 1.6 cm at 6 m); the platform applies the
    # same biased heading to these offsets, so on the deck the bias cancels.
    assert worst < 0.03
    with sqlite3.connect(tmp_path / "s.sqlite") as db:
        rows = db.execute("select version, survey_id from surveys order by version").fetchall()
        (points,) = db.execute("select count(*) from survey_points").fetchone()
    assert rows == [(1, 2), (2, 2)] and points == 16


def test_console_over_the_demo_pauses_resumes_and_refuses_the_survey_in_flight() -> None:
    from gcs.console.app import make_app
    from gcs.console.screens.survey import SurveyScreen

    seen: dict[str, object] = {}

    async def console(ctx: DemoContext) -> None:
        backend = demo_backend(ctx)
        backend.start()
        app = make_app(backend)
        mission = ctx.system.pilot.mission
        async with app.run_test(size=(160, 48)) as keys:
            await wait_for(ctx, lambda: mission.phase.value == "transit")
            await keys.press("p")
            await wait_for(ctx, lambda: mission.phase.value == "hold")
            seen["view"] = backend.view().mission
            await keys.press("r")
            await keys.press("y")  # resuming moves the helicopter: it asks first
            await wait_for(ctx, lambda: mission.phase.value != "hold")
            await keys.press("s")  # in flight: refused, with the reason
            await keys.pause()
            seen["survey"] = (isinstance(app.screen, SurveyScreen), app.last_result)
            seen["events"] = list(backend.events)
        await backend.stop()

    report = run_virtual(DemoOptions(), DemoRun(console=console, duration_s=300))
    assert report["ended"] == "console"
    view = seen["view"]
    assert view.phase == "hold" and view.bucket == 1  # type: ignore[attr-defined]
    events = " ".join(seen["events"])  # type: ignore[arg-type]
    assert "operator: Pause" in events and "mission state hold" in events
    assert "operator: Resume the mission" in events
    opened, why = seen["survey"]  # type: ignore[misc]
    assert not opened and why.startswith("survey refused: the helicopter is airborne (")


def test_mission_view_carries_the_snapshot() -> None:
    from bridge.pilot.snapshot import PilotSnapshot

    buckets = ("delivered", "carried", "waiting", "dropped")
    snap = PilotSnapshot(1.0, "descend", 2, True, 1, 4, 3, 80.0, ("a",), buckets, None, 0.05, False)
    v = mission_view(snap)
    assert (v.phase, v.bucket, v.carrying, v.delivered, v.attempts) == ("descend", 2, True, 1, 3)
    assert v.buckets == ("delivered", "carried", "waiting", "skipped")
    assert v.tracking_error_m == 0.05 and v.alarms == ("a",)


def test_recording_toggled_from_the_console_stops_and_restarts_rows(tmp_path: Path) -> None:
    from gcs.console.app import make_app

    db = tmp_path / "rec.sqlite"
    url = f"sqlite:///{db}"
    engine = open_database(url)
    counts: list[int] = []

    def targets() -> int:
        with sqlite3.connect(db) as conn:
            return int(conn.execute("select count(*) from targets").fetchone()[0])

    async def console(ctx: DemoContext) -> None:
        backend = demo_backend(ctx)
        backend.start()
        app = make_app(backend)
        assert ctx.recording is not None
        flush = ctx.recording.recorder.flush
        async with app.run_test(size=(80, 24)) as keys:
            await wait_for(ctx, lambda: targets() > 0)
            await keys.press("ctrl+r")
            assert not backend.view().recording
            await asyncio.sleep(0.5)  # what was queued before the toggle is written
            await flush()
            counts.append(targets())
            await asyncio.sleep(5.0)
            await flush()
            counts.append(targets())
            await keys.press("ctrl+r")
            assert backend.view().recording
            await asyncio.sleep(3.0)
            await flush()
            counts.append(targets())
        await backend.stop()

    try:
        run_virtual(DemoOptions(), DemoRun(console=console, engine=engine, db_url=url))
    finally:
        engine.dispose()
    off, still_off, on_again = counts
    assert off > 0 and still_off == off
    assert on_again > still_off + 40  # 20 Hz TARGETS recorded again
    with sqlite3.connect(db) as conn:
        kinds = [k for (k,) in conn.execute("select kind from events where source = 'operator'")]
    assert kinds == ["recording.off", "recording.on"]
