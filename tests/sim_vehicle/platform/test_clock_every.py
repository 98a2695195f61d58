"""bridge.clock.every: fixed-rate steps on the virtual clock, async steps, errors, cancel."""

from __future__ import annotations

import asyncio

import pytest

from bridge import clock


def test_every_steps_at_nominal_times_on_the_virtual_clock() -> None:
    times: list[float] = []

    async def main() -> None:
        task = asyncio.ensure_future(clock.every(0.005, times.append))
        await asyncio.sleep(1.0)
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task

    clock.run(main(), speedup=None)
    assert len(times) == 201  # t = 0, 0.005, ... 1.0 inclusive
    assert all(abs(t - 0.005 * i) < 1e-9 for i, t in enumerate(times))


def test_every_awaits_an_async_step_and_catches_up() -> None:
    times: list[float] = []

    async def slow_step(now: float) -> None:
        times.append(now)
        if len(times) == 3:
            await asyncio.sleep(0.05)  # ten periods late: the missed steps run at once

    async def main() -> None:
        task = asyncio.ensure_future(clock.every(0.005, slow_step))
        await asyncio.sleep(0.1)
        task.cancel()

    clock.run(main(), speedup=None)
    assert times[:3] == pytest.approx([0.0, 0.005, 0.01])
    assert times[3:13] == pytest.approx([0.005 * i for i in range(3, 13)])
    assert len(times) == 21


def test_every_ends_with_the_steps_exception() -> None:
    def step(now: float) -> None:
        if now >= 0.02:
            raise RuntimeError("boom")

    async def main() -> None:
        await clock.every(0.01, step)

    with pytest.raises(RuntimeError, match="boom"):
        clock.run(main(), speedup=None)


def test_every_without_catch_up_skips_missed_steps() -> None:
    times: list[float] = []

    async def step(now: float) -> None:
        times.append(now)
        if len(times) == 2:
            await asyncio.sleep(0.1)

    async def main() -> None:
        task = asyncio.ensure_future(clock.every(0.01, step, catch_up=False))
        await asyncio.sleep(0.2)
        task.cancel()

    clock.run(main(), speedup=None)
    assert len(times) < 15
    assert times[2] >= 0.1
