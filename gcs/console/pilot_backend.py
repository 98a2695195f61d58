"""The console's backend over a station and its pilot: the mission controls, the set-point,
the recording toggle, the survey screen and the flight's safety questions (``flight``: is the
helicopter airborne, hand it over when the operator quits; shared by ``deckhand console`` and
the demo).

No Textual here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from bridge.mission import Record
from bridge.pilot import Pilot
from bridge.pilot_state import PilotSnapshot
from bridge.station import Station
from gcs.console.live import StationBackend
from gcs.console.survey_backend import PlaceAntenna, StationSurvey, next_survey_id
from gcs.console.views import MissionView
from gcs.handover import Flight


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
    *,
    recording: Any = None,
    db_url: str = "",
    platform_link: str = "platform",
    place_antenna: PlaceAntenna | None = None,
    set_motion: Callable[[bool], None] | None = None,
    clock: Callable[[], float] | None = None,
) -> StationBackend:
    """A ``StationBackend`` wired to ``pilot`` and ``recording`` (a ``MissionRecording``),
    with its ``survey`` attribute (the survey screen's backend on ``platform_link``, refused
    while the helicopter flies) and its ``flight`` attribute (a ``gcs.handover.Flight``)."""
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
    backend.flight = flight = Flight(station, pilot)
    recorder = recording.recorder if recording is not None else None
    backend.survey = StationSurvey(
        station,
        backend,
        survey_id=next_survey_id(pilot.survey.survey_id if pilot.survey else 0),
        engine=recorder.engine if recorder is not None else None,
        session_id=recorder.session_id if recorder is not None else None,
        platform_link=platform_link,
        place_antenna=place_antenna,
        on_uploaded=pilot.set_survey,
        set_motion=set_motion,
        refusal=flight.survey_refusal,
    )
    return backend
