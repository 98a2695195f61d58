"""Helpers for whole-system runs: the demo on the virtual clock, with a script beside it."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable, Coroutine
from typing import Any

from bridge import clock
from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun, run_demo
from gcs.demo.system import DemoOptions

Script = Callable[[DemoContext], Coroutine[Any, Any, None]]


def run_virtual(
    options: DemoOptions, run: DemoRun, records: list[Record] | None = None
) -> dict[str, Any]:
    """The demo on the virtual clock; returns the report."""
    if records is not None:
        inner = run.script

        async def script(ctx: DemoContext) -> None:
            ctx.system.pilot.add_listener(records.append)
            if inner is not None:
                await inner(ctx)

        run.script = script
    return clock.run(run_demo(options, run), speedup=None)


async def wait_for(ctx: DemoContext, cond: Callable[[], bool], max_s: float = 400.0) -> None:
    """Await a condition on the run's clock (fails the run after ``max_s`` of loop time)."""
    loop = asyncio.get_running_loop()
    end = loop.time() + max_s
    while not cond():
        if loop.time() > end:
            raise AssertionError(f"condition not met within {max_s} s of loop time")
        await asyncio.sleep(0.05)


def phase_is(ctx: DemoContext, *phases: str) -> Callable[[], bool]:
    return lambda: ctx.system.pilot.mission.phase.value in phases


def names(records: list[Record], kind: str | None = None) -> list[str]:
    return [r.name for r in records if kind is None or r.kind == kind]


def gpi_apart_m(a: Any, b: Any) -> float:
    """Metres between two GLOBAL_POSITION_INTs (flat earth)."""
    north = math.radians((b.lat - a.lat) / 1e7) * 6_378_137.0
    east = math.radians((b.lon - a.lon) / 1e7) * 6_378_137.0 * math.cos(math.radians(b.lat / 1e7))
    return math.hypot(north, east)


def gpi_speed_m_s(m: Any) -> float:
    """A GLOBAL_POSITION_INT's ground speed."""
    return math.hypot(m.vx, m.vy) / 100
