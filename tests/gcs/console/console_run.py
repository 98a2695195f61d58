"""Running the console over the demo on the virtual clock, for the key-driven tests."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable
from typing import Any

from demo_helpers import run_virtual
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole, make_app
from gcs.demo.console import demo_backend
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions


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


def run_console(
    script: Callable[[DemoContext, DeckhandConsole, Pilot[int]], Any],
    run: DemoRun | None = None,
    ended: str = "console",
) -> dict[str, Any]:
    """Run ``script(ctx, app, keys)`` in the console over the demo (by default the mission not
    started, for at most 900 s); the report, which says the run ``ended`` so."""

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
    run = run or DemoRun(autostart=False, duration_s=900)
    run.console = console
    report = run_virtual(DemoOptions(), run)
    if failures:
        raise failures[0]
    assert report["ended"] == ended
    return report
