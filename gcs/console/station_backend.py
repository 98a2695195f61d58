"""The console's backend over a station and its pilot: the mission controls, the set-point,
the recording toggle, the survey screen, the flight's safety questions (``flight``: is the
helicopter airborne, hand it over when the operator quits) and the summary at the mission's
end (``summary``: the mission's own figures; the demo gives its fuller report); shared by
``deckhand console`` and the demo.

No Textual here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from bridge.mission import Record
from bridge.pilot.pilot import Pilot
from bridge.pilot.snapshot import PilotSnapshot
from bridge.station.station import Station
from gcs.console.live import StationBackend
from gcs.console.survey_backend import StationSurvey
from gcs.console.views import MissionView
from gcs.handover import Flight
from gcs.runtime.report import mission_report
from gcs.survey.service import PlaceAntenna, SetMotion, SurveyService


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
        waiting_for=snap.waiting_for,
        buckets=states,
        tracking_error_m=snap.tracking_error_m,
        latency_s=snap.latency_s,
        latency_estimated=snap.latency_estimated,
    )


def _setpoint(pilot: Pilot) -> tuple[float, float, float] | None:
    sp = pilot.setpoint
    return None if sp is None else (sp.lat_deg, sp.lon_deg, sp.alt_m)


def _actions(pilot: Pilot, recording: Any) -> Callable[[str], str]:
    def act(name: str) -> str:
        if name == "recording.toggle":
            if recording is None:
                return "no database: nothing is recorded"
            return "recording on" if recording.toggle() else "recording off"
        return pilot.act(name)

    return act


def pilot_backend(
    station: Station,
    pilot: Pilot,
    surveys: SurveyService,
    *,
    recording: Any = None,
    db_url: str = "",
    place_antenna: PlaceAntenna | None = None,
    set_motion: SetMotion | None = None,
    clock: Callable[[], float] | None = None,
) -> StationBackend:
    """A ``StationBackend`` wired to ``pilot`` and ``recording`` (a ``MissionRecording``),
    with its ``survey`` attribute (the survey screen's backend: a guided survey of the
    runtime's ``surveys`` service, refused while the helicopter flies) and its ``flight``
    attribute (a ``gcs.handover.Flight``, the service's when it has one)."""
    backend = StationBackend(
        station,
        db_url=db_url,
        recording=lambda: recording is not None and bool(recording.enabled),
        mission=lambda: mission_view(pilot.snapshot()),
        actions=_actions(pilot, recording),
        setpoint=lambda: _setpoint(pilot),
        clock=clock,
    )

    def log_record(rec: Record) -> None:
        detail = f": {rec.detail}" if rec.detail else ""
        backend.log(rec.time_s, f"mission {rec.kind} {rec.name}{detail}")

    pilot.add_listener(log_record)
    backend.mission_start = lambda: pilot.mission.report.started_s
    backend.summary = lambda: mission_report(pilot) if pilot.snapshot().finished else None
    if surveys.flight is None:
        surveys.flight = Flight(station, pilot)
    backend.flight = surveys.flight
    recorder = recording.recorder if recording is not None else None
    backend.survey = StationSurvey(
        surveys,
        session_id=recorder.session_id if recorder is not None else None,
        place_antenna=place_antenna,
        set_motion=set_motion,
    )
    return backend
