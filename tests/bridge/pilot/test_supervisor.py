"""The supervisor: a fault is counted, a new one alarmed once, a task restarted."""

from __future__ import annotations

import asyncio
import logging

import pytest

from bridge import clock
from bridge.pilot.supervisor import MAX_FAULT_ALARMS, RESTART_S, Supervisor, one_line


def test_one_line() -> None:
    assert one_line(ValueError("math domain error")) == "ValueError: math domain error"
    assert one_line(RuntimeError("first\nsecond")) == "RuntimeError: first"
    assert one_line(KeyError()) == "KeyError"


def test_each_new_fault_once_with_its_traceback(
    caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    heard: list[tuple[str, str]] = []
    sup = Supervisor(lambda where, text: heard.append((where, text)))
    # A CLI test in this process may have set up logging, which stops propagation.
    monkeypatch.setattr(logging.getLogger("deckhand"), "propagate", True)

    def boom(n: int) -> None:
        raise ValueError(f"bad {n}")

    with caplog.at_level(logging.ERROR, logger="deckhand.pilot"):
        sup.call("tick", boom, 1)
        sup.call("event", boom, 1)  # the same fault on another path
        sup.call("tick", boom, 2)
        sup.call("tick", lambda: None)
    assert heard == [("tick", "ValueError: bad 1"), ("tick", "ValueError: bad 2")]
    assert sup.faults == 3
    assert [r.exc_info is not None for r in caplog.records] == [True, True]
    for n in range(3, 3 + 2 * MAX_FAULT_ALARMS):
        sup.call("tick", boom, n)
    assert len(heard) == MAX_FAULT_ALARMS and sup.faults == 3 + 2 * MAX_FAULT_ALARMS


def test_a_failing_handler_does_not_escape() -> None:
    def handler(where: str, text: str) -> None:
        raise RuntimeError("the handler too")

    sup = Supervisor(handler)
    sup.call("tick", lambda: 1 / 0)
    assert sup.faults == 1


def test_keep_restarts_a_task_that_raises_or_ends() -> None:
    heard: list[str] = []
    runs: list[float] = []
    sup = Supervisor(lambda where, text: heard.append(text))

    async def flaky() -> None:
        runs.append(asyncio.get_running_loop().time())
        if len(runs) == 1:
            raise OSError("gone")
        if len(runs) == 2:
            return  # ended on its own
        await asyncio.sleep(100.0)

    async def main() -> None:
        task = asyncio.create_task(sup.keep("timer", flaky))
        await asyncio.sleep(3 * RESTART_S)
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)
        ends = asyncio.create_task(sup.keep("events", lambda: asyncio.sleep(0), may_end=True))
        await asyncio.wait_for(ends, 1.0)

    clock.run(main(), speedup=None)
    assert len(runs) == 3 and runs[1] - runs[0] == pytest.approx(RESTART_S)
    assert heard == ["OSError: gone", "RuntimeError: timer stopped on its own"]
