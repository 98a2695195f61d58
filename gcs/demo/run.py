"""One demo run: the system up, recorded, the mission started, run until done, the report.

``run_demo(options, run)`` is a coroutine for the run's loop (``bridge.clock.run`` chooses the
clock); it returns the report dict the issue specifies, and stores it in the session as a
``mission.report`` event. ``DemoRun.console`` is an optional coroutine factory: given the live
``DemoContext`` it runs the console and returns when the operator quits (the run then ends
too). When the mission ends with the console up, the report is made then
(``DemoContext.report``, which the console shows as its summary) and the run goes on until the
operator quits (or a stop signal): ``ended`` stays ``finished``. ``script`` lets a test act on
the running system (cut the link, spoof a frame) while the mission flies.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Coroutine
from dataclasses import dataclass
from typing import Any

from gcs.demo.system import DemoOptions, DemoSystem
from gcs.runtime.recording import MissionRecording
from gcs.runtime.report import mission_report

POLL_S = 0.25


@dataclass(slots=True)
class DemoContext:
    """What is running: the system, its recording and the database URL."""

    system: DemoSystem
    recording: MissionRecording | None
    db_url: str
    #: The report, made when the mission ended (None before).
    report: dict[str, Any] | None = None
    #: The console has closed, the run going on headless (until the mission ends).
    headless: bool = False


ConsoleFn = Callable[[DemoContext], Coroutine[Any, Any, None]]
ScriptFn = Callable[[DemoContext], Coroutine[Any, Any, None]]


class ConsoleFailed(Exception):
    """The console ended on an error (Textual has shown it), not by the operator's quit."""


@dataclass(slots=True)
class DemoRun:
    """How long, where to record, and what else runs beside the mission."""

    duration_s: float | None = None
    engine: Any = None  # a SQLAlchemy Engine, or None: no recording
    db_url: str = ""
    console: ConsoleFn | None = None
    script: ScriptFn | None = None
    autostart: bool = True
    until: Callable[[DemoContext], bool] | None = None  # end early when this holds


async def _wait_for_end(ctx: DemoContext, run: DemoRun, console: asyncio.Task[None] | None) -> str:
    """Why the run ended: finished, duration, console or a component's failure."""
    loop = asyncio.get_running_loop()
    end = None if run.duration_s is None else loop.time() + run.duration_s
    pilot = ctx.system.pilot

    def why() -> str | None:
        if pilot.snapshot().finished and ctx.report is None:
            ctx.report = demo_report(ctx.system, run.db_url, "finished")  # the end's figures
        if ctx.report is not None and (console is None or console.done() or ctx.headless):
            return "finished"
        if end is not None and loop.time() >= end and ctx.report is None:
            return "duration"  # once ended, the console's summary stays until the operator quits
        if run.until is not None and run.until(ctx):
            return "until"
        if console is not None and console.done():
            console.result()  # a console that failed (ConsoleFailed) fails the run
            return "console"
        failure = ctx.system.failed_task()
        if failure is not None:
            raise failure
        return None

    ended = await ctx.system.runtime.run_until(why, poll_s=POLL_S)
    assert ended is not None  # no stop event: only ``why`` ends it
    return ended


async def run_demo(options: DemoOptions, run: DemoRun) -> dict[str, Any]:
    """Run the demo; returns the report."""
    system = DemoSystem(options, run.engine)
    tasks: list[asyncio.Task[None]] = []
    try:
        await system.start()
        ctx = DemoContext(system, system.recording, run.db_url)
        console: asyncio.Task[None] | None = None
        if run.console is not None:
            console = asyncio.create_task(run.console(ctx))
            tasks.append(console)
        if run.script is not None:
            tasks.append(asyncio.create_task(run.script(ctx)))
        await asyncio.sleep(0)  # let the script and the console attach their listeners first
        if run.autostart:
            system.pilot.start()
        ended = await _wait_for_end(ctx, run, console)
        report = ctx.report or demo_report(system, run.db_url, ended)  # before the teardown
        _store_report(system, report)
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        await system.stop()
    return report


def _store_report(system: DemoSystem, report: dict[str, Any]) -> None:
    """The report into the session, as its ``mission.report`` event (recording on or not)."""
    recording = system.recording
    if recording is not None and recording.started:
        station = system.station
        recording.recorder.event(station.wall_time(station.now()), "mission.report", "demo", report)


def demo_report(system: DemoSystem, db_url: str, ended: str) -> dict[str, Any]:
    """The report: the mission's own figures (``mission_report``), then the simulators'."""
    pilot = system.pilot
    rep = pilot.mission.report
    stats = system.station.stats()["platform"]
    report = mission_report(pilot)
    report.update({
        "tracking_error_m": system.tracker.figures(),
        "platform_link": {
            "sent": system.platform_frames_sent,
            "received": stats.messages,
            "crc_errors": stats.crc_errors,
            "seq_gaps": stats.lost,
            "invalid_values": stats.invalid_values,
        },
        "db": db_url,
        "tracking_error_low_m": system.tracker.low_figures(),
        "tracking_error_by_phase_m": system.tracker.phase_figures(),
        "flavor": system.options.flavor,
        "case": demo_case(system.options),
        "waiting_for": pilot.snapshot().waiting_for,
        "ended": ended,
        "skipped": list(rep.skipped),
        "dropped": list(rep.dropped),
        "alarm_episodes": pilot.mission.alarms.total,
        "simulator_cargo": system.vehicle.cargo.log.as_dict() if system.vehicle.cargo else {},
    })  # fmt: skip
    return report


def demo_case(options: DemoOptions) -> dict[str, Any]:
    """What the run flew: the platform's course, speed and GPS, and its radio link."""
    radio = options.radio
    return {
        "course": options.course,
        "speed_m_s": options.speed_m_s,
        "gps": options.gps,
        "seed": options.seed,
        "radio": {"baud": radio.baud, "loss": radio.loss, "ber": radio.ber,
                  "latency_s": radio.latency_s, "jitter_s": radio.jitter_s,
                  "burst_s": radio.burst_s},
    }  # fmt: skip
