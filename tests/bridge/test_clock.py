"""bridge.clock's elastic loop: a sped-up clock that waits for its timers when the machine cannot
keep up, instead of running ahead of the simulation it drives (the MAVSDK demo under load: the
simulated platform fell behind the clock, its frames numbered at 20 Hz arrived at 11 Hz and the
bridge rejected them as jumps, and buckets were lost)."""

from __future__ import annotations

import asyncio
import itertools
import time

import pytest

from bridge import clock

SPEEDUP = 4.0
PERIOD_S = 0.05
#: Each step costs twice its period of loop time at SPEEDUP: the machine cannot keep up.
COST_S = 2 * PERIOD_S / SPEEDUP
STEPS = 40


def _overloaded(elastic: bool) -> tuple[list[float], list[float]]:
    """Run STEPS overloaded steps; each step's lag behind its nominal time, and every clock
    reading taken."""
    lags: list[float] = []
    readings: list[float] = []

    async def main() -> None:
        loop = asyncio.get_running_loop()

        def step(nominal: float) -> None:
            readings.append(loop.time())
            lags.append(loop.time() - nominal)
            end = time.monotonic() + COST_S  # real work, not a wait
            while time.monotonic() < end:
                pass
            readings.append(loop.time())

        task = asyncio.ensure_future(clock.every(PERIOD_S, step))
        while len(lags) < STEPS:
            await asyncio.sleep(PERIOD_S)
        task.cancel()

    clock.run(main(), speedup=SPEEDUP, elastic=elastic)
    return lags, readings


def test_a_sped_up_clock_runs_ahead_of_steps_the_machine_cannot_keep_up_with() -> None:
    lags, _ = _overloaded(elastic=False)
    # each step took at least 2 periods of loop time: the lag grows by at least one a step
    assert lags[STEPS - 1] >= (STEPS - 2) * PERIOD_S


def test_the_elastic_clock_waits_for_its_timers_and_never_runs_backwards() -> None:
    lags, readings = _overloaded(elastic=True)
    assert len(lags) >= STEPS
    # at most the allowed lag, plus one step's own cost: not the growing lag above
    assert max(lags) < 1.0, max(lags)
    assert all(b >= a for a, b in itertools.pairwise(readings))


def test_a_timer_set_in_the_past_holds_the_elastic_clock_for_one_iteration_only() -> None:
    seen: dict[str, float] = {}

    async def main() -> None:
        loop = asyncio.get_running_loop()
        assert isinstance(loop, clock.ElasticTimeLoop)
        await asyncio.sleep(1.0)
        fired = loop.create_future()
        loop.call_at(0.0, fired.set_result, None)  # long overdue on purpose
        await fired
        before = loop.time()
        await asyncio.sleep(2.0)  # the clock runs on: this wait ends
        seen["after"], seen["before"], seen["held"] = loop.time(), before, loop.held_s

    clock.run(main(), speedup=SPEEDUP, elastic=True)
    assert seen["after"] >= seen["before"] + 2.0
    assert seen["held"] < 1.0, seen  # one iteration's standstill, not the second it was late


def test_elastic_needs_a_real_clock() -> None:
    loop = clock.new_event_loop(None, elastic=True)
    assert isinstance(loop, clock.VirtualTimeLoop)
    loop.close()
    with pytest.raises(ValueError, match="speedup must be positive"):
        clock.new_event_loop(-1.0, elastic=True)
