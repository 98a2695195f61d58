"""The console over the demo: ``StationBackend`` wired to the pilot, the recording and the survey.

``demo_backend(ctx)`` builds the console's backend for a running demo (mission view from the
pilot's snapshot, operator actions to the pilot, the set-point being sent, the pilot's records
in the event log, and the survey screen's backend with the simulated platform's antenna moved
to each point as the operator goes). ``run_console(ctx)`` runs the Textual app on the demo's
loop until the operator quits. Textual is imported only inside ``run_console``.
"""

from __future__ import annotations

from collections.abc import Callable

from bridge.mission import Record
from bridge.pilot import Pilot
from bridge.pilot_state import PilotSnapshot
from gcs.console.live import StationBackend
from gcs.console.survey_backend import StationSurvey, next_survey_id
from gcs.console.views import MissionView
from gcs.demo_run import DemoContext


def mission_view(snap: PilotSnapshot) -> MissionView:
    """The console's mission panel from the pilot's snapshot."""
    states = tuple(s if s != "dropped" else "skipped" for s in snap.buckets)
    return MissionView(
        phase=snap.phase,
        bucket=snap.bucket,
        carrying=snap.carrying,
        delivered=snap.delivered,
        total=snap.total,
        attempts=snap.attempts,
        elapsed_s=snap.elapsed_s,
        alarms=snap.alarms,
        buckets=states,
        tracking_error_m=snap.tracking_error_m,
    )


def _setpoint(pilot: Pilot) -> tuple[float, float, float] | None:
    sp = pilot.setpoint
    return None if sp is None else (sp.lat_deg, sp.lon_deg, sp.alt_m)


def _actions(ctx: DemoContext) -> Callable[[str], str]:
    pilot = ctx.system.pilot

    def act(name: str) -> str:
        if name == "recording.toggle":
            if ctx.recording is None:
                return "no database: nothing is recorded"
            return "recording on" if ctx.recording.toggle() else "recording off"
        return pilot.act(name)

    return act


def demo_backend(ctx: DemoContext) -> StationBackend:
    """The console backend of a running demo, with its ``survey`` attribute."""
    system, pilot = ctx.system, ctx.system.pilot
    backend = StationBackend(
        system.station,
        db_url=ctx.db_url,
        recording=lambda: ctx.recording is not None and ctx.recording.enabled,
        mission=lambda: mission_view(pilot.snapshot()),
        actions=_actions(ctx),
        setpoint=lambda: _setpoint(pilot),
    )

    def log_record(rec: Record) -> None:
        detail = f": {rec.detail}" if rec.detail else ""
        backend.log(rec.time_s, f"mission {rec.kind} {rec.name}{detail}")

    pilot.add_listener(log_record)
    survey_id = next_survey_id(pilot.survey.survey_id if pilot.survey else 0)
    engine = ctx.recording.recorder.engine if ctx.recording is not None else None
    session = ctx.recording.recorder.session_id if ctx.recording is not None else None
    backend.survey = StationSurvey(  # type: ignore[attr-defined]
        system.station,
        backend,
        survey_id=survey_id,
        engine=engine,
        session_id=session,
        place_antenna=system.platform.sim.set_antenna_on,
        on_uploaded=pilot.set_survey,
        set_motion=system.platform.sim.set_motion,
    )
    return backend


async def run_console(ctx: DemoContext) -> None:
    """Run the console on this loop until the operator quits."""
    from gcs.console.app import make_app

    backend = demo_backend(ctx)
    backend.start()
    try:
        await make_app(backend).run_async()
    finally:
        await backend.stop()
