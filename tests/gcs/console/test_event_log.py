"""The event log in mission time and in order: ``T+`` seconds from the mission's start, before it
seconds since the console opened, never negative; a late event (a link's, through the
station's queue) goes in at its time, and the log on the screen is drawn again in order (the
backend on its own, then the demo's console over both simulators on the virtual clock)."""

from __future__ import annotations

from typing import Any

import pytest
from console_run import run_console, until
from textual.pilot import Pilot

from bridge.station.station import LinkSpec, Station
from gcs.console.app import DeckhandConsole
from gcs.console.live import StationBackend
from gcs.console.widgets.event_log import EventLog
from gcs.demo.run import DemoContext, DemoRun

pytestmark = pytest.mark.timeout(180)


def backend_at(t0: float) -> StationBackend:
    station = Station([LinkSpec("platform", "udp:127.0.0.1:0", "platform")])
    now = {"t": t0}
    return StationBackend(station, clock=lambda: now["t"])


def seconds(line: str, start: float | None) -> float:
    """A log line's time back on the station's clock (``start``: the mission's)."""
    stamp = line[:8]
    if stamp.startswith("T+"):
        assert start is not None
        return start + float(stamp[2:])
    return float(stamp)


def test_lines_go_in_time_order_and_never_before_zero() -> None:
    b = backend_at(100.0)
    b.log(101.0, "a")
    b.log(103.0, "c")
    b.log(102.0, "b late")  # arrived after c
    b.log(99.0, "before the console")
    assert [line[10:] for line in b.events] == ["before the console", "a", "b late", "c"]
    assert b.events[0].startswith("     0.0") and b.events_reordered == 2
    start = 105.0
    b.mission_start = lambda: start
    b.log(107.5, "flying")
    b.log(104.0, "late, from before the start")
    assert list(b.log_lines)[-2:] == ["     4.0  late, from before the start", "T+   2.5  flying"]
    assert [seconds(x, start) for x in b.log_lines] == [0.0, 1.0, 2.0, 3.0, 4.0, 107.5]


def test_a_full_log_keeps_its_newest_lines_in_order() -> None:
    b = backend_at(0.0)
    for k in range(250):
        b.log(float(k), str(k))
    b.log(100.5, "late")
    lines = list(b.events)
    assert len(lines) == 200 and lines[0].endswith("  51") and "late" in lines[50]


def test_the_live_log_is_in_mission_time_and_in_order() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        pilot = ctx.system.pilot
        await until(ctx, app, lambda: bool(app.backend.events), 30)  # the links come up
        await keys.press("m")
        await keys.press("y")
        await until(ctx, app, lambda: pilot.mission.phase.value == "align", 300)
        ctx.system.cut_platform_link()  # link events late through the queue, beside the pilot's
        t = ctx.system.station.now()
        await until(ctx, app, lambda: ctx.system.station.now() > t + 3.0, 60)
        ctx.system.cut_platform_link(False)
        await until(ctx, app, lambda: "platform active" in "".join(app.backend.events), 60)
        app.tick()
        await keys.pause()
        seen["start"] = pilot.mission.report.started_s
        seen["log"] = list(app.backend.log_lines)
        seen["shown"] = [strip.text for strip in app.main.query_one(EventLog).lines]
        seen["reordered"] = app.backend.events_reordered
        await keys.press("q")
        await keys.press("h")  # flying: hand it to the autopilot's hold, then the app quits

    run_console(script, DemoRun(autostart=False, duration_s=900))
    start = seen["start"]
    times = [seconds(line, start) for line in seen["log"]]
    assert times == sorted(times) and min(times) >= 0.0
    assert any(line.startswith("T+") for line in seen["log"])
    assert any(not line.startswith("T+") for line in seen["log"])  # before the start
    assert "mission operator start" in next(x for x in seen["log"] if x.startswith("T+   0.0"))
    # (a wrapped line goes on under its text, its time column blank)
    shown = [seconds(line, start) for line in seen["shown"] if line[:8].strip()]
    assert shown == sorted(shown) and len(shown) >= 10
