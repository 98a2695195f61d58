"""The console over the demo: ``StationBackend`` wired to the pilot, the recording and the survey.

``demo_backend(ctx)`` builds the console's backend for a running demo (mission view from the
pilot's snapshot, operator actions to the pilot, the set-point being sent, the pilot's records
in the event log, the survey screen's backend with the simulated platform's antenna moved
to each point as the operator goes, and the run's report as the summary once the mission has
ended). ``run_console(ctx)`` runs the Textual app on the demo's loop until the operator quits
(the mission's end does not close it); when the operator chose to keep running headless it
then waits (the demo goes on until the mission ends, ``--duration`` or ctrl+c). Textual is
imported only inside ``run_console``.
"""

from __future__ import annotations

import asyncio
import sys

from gcs.console.live import StationBackend
from gcs.console.station_backend import mission_view, pilot_backend
from gcs.demo.run import ConsoleFailed, DemoContext

__all__ = ["demo_backend", "mission_view", "run_console"]


def demo_backend(ctx: DemoContext) -> StationBackend:
    """The console backend of a running demo, with its ``survey`` attribute."""
    system = ctx.system
    surveys = system.runtime.survey
    assert surveys is not None  # the demo's runtime has a pilot, so a survey service
    backend = pilot_backend(
        system.station,
        system.pilot,
        surveys,
        recording=ctx.recording,
        db_url=ctx.db_url,
        place_antenna=system.platform.sim.set_antenna_on,
        set_motion=system.platform.sim.set_motion,
    )
    backend.summary = lambda: ctx.report  # the run's report, made when the mission ended
    return backend


async def run_console(ctx: DemoContext) -> None:
    """Run the console on this loop until the operator quits."""
    from gcs.console.app import make_app

    backend = demo_backend(ctx)
    backend.start()
    app = make_app(backend)
    try:
        await app.run_async()
    finally:
        await backend.stop()
    if app.return_code:
        raise ConsoleFailed(f"the console failed (status {app.return_code})")
    if app.farewell:
        print(f"deckhand demo: {app.farewell}", file=sys.stderr, flush=True)
    if app.headless:
        ctx.headless = True
        await asyncio.Event().wait()  # the run ends without us now
