"""Keeping a runtime going without a front end: the console's "keep running headless".

``run_headless(rt, command, safe_action)`` flies on until SIGTERM or SIGINT, the mission's end
or a task's. The pilot, the station and the recorder (with its status line in the log) go on
as they are. A signal with the helicopter still flying hands it to the autopilot's
``safe_action`` first (unless it was handed over already), and says what happened on one line.
"""

from __future__ import annotations

import asyncio
import signal
import sys

from bridge.mission.config import FailsafeAction
from gcs.runtime.core import Runtime


async def run_headless(rt: Runtime, command: str, safe_action: FailsafeAction = "hold") -> None:
    """Fly on without a front end until a signal, the mission's end or the pilot's."""
    from gcs.handover import Flight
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
    flight = Flight(rt.station, pilot)
    if stop.is_set() and pilot.handed_over is None and flight.airborne() is not None:
        line = await flight.hand_over(safe_action, reason=f"{command} stopped by a signal")
        print(f"deckhand {command}: {line}", file=sys.stderr, flush=True)
