"""Keeping a runtime going without a front end: the console's "keep running headless".

``run_headless(rt, command, safe_action)`` flies on until SIGTERM or SIGINT, the mission's end
or a task's. The pilot, the station and the recorder (with its status line in the log) go on
as they are. A signal with the helicopter still flying hands it to the autopilot's
``safe_action`` first (unless it was handed over already), and says what happened on one line:
``hand_over_if_flying``, which ``deckhand bridge`` runs on its signals too.
"""

from __future__ import annotations

import asyncio
import signal
import sys

from bridge.mission.config import FailsafeAction
from gcs.runtime.core import Runtime


async def run_headless(rt: Runtime, command: str, safe_action: FailsafeAction = "hold") -> None:
    """Fly on without a front end until a signal, the mission's end or the pilot's."""
    from gcs.live_recording import log

    pilot = rt.pilot
    if pilot is None:
        raise ValueError("a headless run needs the runtime's pilot")
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    signals = (signal.SIGTERM, signal.SIGINT)
    for sig in signals:
        loop.add_signal_handler(sig, stop.set)
    pilot.add_listener(lambda r: log.info("mission %s %s: %s", r.kind, r.name, r.detail))
    try:
        await rt.run_until(lambda: pilot.snapshot().finished or rt.task_ended(), stop)
    finally:
        for sig in signals:
            loop.remove_signal_handler(sig)
    if stop.is_set():
        await hand_over_if_flying(rt, command, safe_action)


async def hand_over_if_flying(rt: Runtime, command: str, safe_action: FailsafeAction) -> str | None:
    """Stopped by a signal with the helicopter flying (and not handed over yet): hand it to the
    autopilot's ``safe_action`` and wait, bounded, for its answer (``Flight.hand_over``, the
    console's quit too). Says what happened on one line, in the log and on standard error;
    returns that line (None when there was nothing to hand over)."""
    from gcs.handover import Flight
    from gcs.live_recording import log

    pilot = rt.pilot
    if pilot is None or pilot.handed_over is not None:
        return None
    flight = Flight(rt.station, pilot)
    if flight.airborne() is None:
        return None
    line = await flight.hand_over(safe_action, reason=f"{command} stopped by a signal")
    log.info("hand-over: %s", line)
    print(f"deckhand {command}: {line}", file=sys.stderr, flush=True)
    return line
