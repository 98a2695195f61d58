"""The survey screen's backend (``SurveyBackend`` of screens/survey.py): a view over the service.

``StationSurvey`` asks the runtime's ``SurveyService`` (``gcs.survey.service``) for a guided
survey and hands the screen its ``SurveyWorkflow``. The service feeds the workflow the
platform's messages, saves it (``save``: a new version in the surveys table, through
``gcs.storage.surveys``) and sends its upload from its own task, so leaving the screen does not
stop an upload in flight. ``pump`` (each screen tick) only tells the service that the operator
works on the survey (a simulated platform is then held still). ``refusal()`` is the service's
("survey refused: the helicopter is airborne (climb_out)", "... bucket 2 is on the hook"). No
Textual, no SQL and no retries here.
"""

from __future__ import annotations

from gcs.survey.service import NoDatabase, PlaceAntenna, SetMotion, SurveyService
from gcs.survey.workflow import SurveyWorkflow


class StationSurvey:
    """The console's guided survey on the runtime's survey service."""

    def __init__(
        self,
        service: SurveyService,
        *,
        session_id: int | None = None,
        place_antenna: PlaceAntenna | None = None,
        set_motion: SetMotion | None = None,
        duration_s: float = 10.0,
    ) -> None:
        self.service = service
        self.session_id = session_id
        self.workflow: SurveyWorkflow = service.guided(
            place_antenna=place_antenna, set_motion=set_motion, duration_s=duration_s
        )
        self.saved_version: int | None = None

    def now(self) -> float:
        return self.service.now()

    def refusal(self) -> str | None:
        """Why the survey may not start or go on now, as one line, or None when it may."""
        return self.service.refusal()

    def pump(self) -> None:
        """The operator is on the survey screen (the service sends; it holds a sim platform)."""
        self.service.attend()

    def save(self) -> str:
        """Store the survey as a new version; one line saying what was done."""
        wf = self.workflow
        if wf.offsets is None or wf.heading0_deg is None or 0 not in wf.marks:
            return "nothing to save yet: mark the reference and all eight points first"
        try:
            saved = self.service.save_workflow(wf, self.session_id)
        except NoDatabase:
            return "no database: the survey was not saved"
        self.saved_version = saved.version
        return f"survey {wf.survey_id} saved as version {saved.version}"
