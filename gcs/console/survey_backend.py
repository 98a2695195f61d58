"""The survey screen's backend over a running station (``SurveyBackend`` of screens/survey.py).

``StationSurvey`` owns a ``SurveyWorkflow`` fed with the station's platform messages (through
the console's ``StationBackend`` listener), sends what the workflow wants to send on the
platform link (``pump``), and saves the result as a new version in the surveys table
(``save``). When the platform accepts the upload, ``on_uploaded(survey)`` tells whoever flies
the mission that these are now the offsets (the demo's pilot). ``refusal()`` says why no
survey may start now ("survey refused: the helicopter is airborne (climb_out)", "... bucket 2
is on the hook"; from ``gcs.handover.Flight``): while it does, the workflow takes no step,
nothing is sent and the platform is not held. No Textual here.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from sqlalchemy import Engine, func, insert, select

from bridge.station import Station
from gcs.console.live import StationBackend
from gcs.storage.models_vehicle import SurveyPointRow, SurveyRow
from gcs.survey_workflow import SurveyWorkflow
from protocol import Ack, Status, Survey, Targets
from protocol.messages import ACK_ACCEPTED

PlaceAntenna = Callable[[int | None], None]


def next_survey_id(current: int) -> int:
    """The id after ``current``, within the 1..255 that STATUS can report."""
    return current % 255 + 1


class StationSurvey:
    """Survey workflow, timing, saving and sending for the console on a live station."""

    def __init__(
        self,
        station: Station,
        backend: StationBackend,
        *,
        survey_id: int,
        engine: Engine | None = None,
        session_id: int | None = None,
        platform_link: str = "platform",
        place_antenna: PlaceAntenna | None = None,
        on_uploaded: Callable[[Survey], None] | None = None,
        set_motion: Callable[[bool], None] | None = None,
        duration_s: float = 10.0,
        refusal: Callable[[], str | None] | None = None,
    ) -> None:
        self.station = station
        self.engine = engine
        self.session_id = session_id
        self.platform_link = platform_link
        self.on_uploaded = on_uploaded
        self.set_motion = set_motion
        self._holding = False
        self._refusal = refusal
        self.workflow = SurveyWorkflow(
            survey_id, duration_s, place_antenna=place_antenna, refusal=self.refusal
        )
        self.saved_version: int | None = None
        self.sent = 0
        self._announced = False
        backend.add_listener(self.on_platform)

    def now(self) -> float:
        return self.station.now()

    def refusal(self) -> str | None:
        """Why the survey may not start or go on now, as one line, or None when it may."""
        why = self._refusal() if self._refusal is not None else None
        return None if why is None else f"survey refused: {why}"

    def on_platform(self, msg: object, t: float) -> None:
        """A platform message from the station (the console backend's listener)."""
        wf = self.workflow
        if isinstance(msg, Targets):
            wf.on_targets(msg, t)
        elif isinstance(msg, Status):
            wf.on_status(msg, t)
        elif isinstance(msg, Ack):
            wf.on_ack(msg, t)
        self._check_uploaded()

    def pump(self) -> None:
        """Send the SURVEY frames that are due on the platform link.

        With ``set_motion`` (a simulated platform), the platform is stopped while the survey
        screen works and let go again once the platform uses the new survey. While the survey
        is refused nothing is sent and the platform is not held.
        """
        if self.refusal() is not None:
            self._hold_platform(False)
            return
        self._hold_platform(self.workflow.step != "done")
        for frame in self.workflow.outgoing(self.now()):
            if self.station.send(self.platform_link, frame):
                self.sent += 1

    def _hold_platform(self, hold: bool) -> None:
        if self.set_motion is not None and hold != self._holding:
            self._holding = hold
            self.set_motion(not hold)

    def release_platform(self) -> None:
        """Let a held platform drive again (the operator left the survey)."""
        self._hold_platform(False)

    def _check_uploaded(self) -> None:
        wf = self.workflow
        if self._announced or wf.ack_result != ACK_ACCEPTED or wf.offsets is None:
            return
        self._announced = True
        if self.on_uploaded is not None:
            self.on_uploaded(Survey(wf.survey_id, wf.offsets))

    def save(self) -> str:
        """Store the survey as a new version; one line saying what was done."""
        wf = self.workflow
        if wf.offsets is None or wf.heading0_deg is None or 0 not in wf.marks:
            return "nothing to save yet: mark the reference and all eight points first"
        if self.engine is None:
            return "no database: the survey was not saved"
        with self.engine.begin() as conn:
            version = (conn.execute(select(func.max(SurveyRow.version))).scalar() or 0) + 1
            result = conn.execute(insert(SurveyRow).values(self._survey_row(version)))
            key = result.inserted_primary_key
            assert key is not None
            conn.execute(insert(SurveyPointRow), self._point_rows(int(key[0])))
        self.saved_version = version
        return f"survey {wf.survey_id} saved as version {version}"

    def _survey_row(self, version: int) -> dict[str, object]:
        wf = self.workflow
        ref = wf.marks[0]
        return {
            "session_id": self.session_id,
            "version": version,
            "survey_id": wf.survey_id,
            "created_at_s": time.time(),
            "heading0_deg": wf.heading0_deg,
            "ref_lat_deg": ref.lat_deg,
            "ref_lon_deg": ref.lon_deg,
            "ref_alt_m": ref.alt_m,
            "ref_spread_m": ref.spread_m,
            "ref_n_fixes": ref.n_fixes,
        }

    def _point_rows(self, row_id: int) -> list[dict[str, object]]:
        wf = self.workflow
        assert wf.offsets is not None
        rows: list[dict[str, object]] = []
        for i, (forward, right) in enumerate(wf.offsets, start=1):
            m = wf.marks[i]
            rows.append(
                {
                    "survey_row_id": row_id,
                    "point": i,
                    "lat_deg": m.lat_deg,
                    "lon_deg": m.lon_deg,
                    "alt_m": m.alt_m,
                    "spread_m": m.spread_m,
                    "n_fixes": m.n_fixes,
                    "forward_m": forward,
                    "right_m": right,
                }
            )
        return rows
