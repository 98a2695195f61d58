"""The survey service: saved surveys, their upload to the platform, and the guided survey.

One per platform link, in the runtime beside the station, the recorder and the pilot::

    service = SurveyService(station, engine, "platform", flight, pilot=pilot)
    service.start()                        # on the station's loop: its own tasks
    saved = service.latest()               # storage: save, import_offsets, saved, latest, load
    up = service.upload(Survey(saved.survey_id, saved.offsets), version=saved.version)
    accepted = await service.wait(up, timeout_s=10.0)
    await service.stop()

Storage goes through ``gcs.storage.surveys`` only, one transaction per call. An upload is
re-sent every ``resend_s`` from the service's own task until the platform ACKs that SURVEY or
its STATUS shows the survey loaded; every frame goes out through ``Station.send_platform``, so
the link has one sequence counter whoever sends on it. With a ``pilot`` the service keeps the
platform holding the survey the pilot flies with (uploaded when a STATUS shows the platform
without it: the bridge uploads without a console), tells the pilot of a new survey the
platform accepted (``Pilot.set_survey``) and notes each upload in the pilot's records.

``guided(...)`` starts the guided survey (``SurveyWorkflow``): the service feeds it the
platform's messages and sends what it is due, so an upload goes on when the console's survey
screen closes. With a ``flight`` (``gcs.handover.Flight``), ``refusal()`` says why no survey may
start now (the helicopter airborne, a bucket on the hook): the workflow takes no step, the
platform is not held, and ``upload`` of another survey than the pilot's raises
``SurveyRefused``. No Textual here.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from sqlalchemy import Engine

from bridge.clock import every
from bridge.mission import Record
from bridge.mission.commands import RecordKind
from bridge.station.station import PlatformMessage, Station, Subscription
from gcs.storage import surveys as store
from gcs.storage.surveys import SavedSurvey
from gcs.survey.upload import Upload
from gcs.survey.workflow import SurveyWorkflow
from protocol import Ack, Status, Survey, Targets

if TYPE_CHECKING:
    from bridge.pilot.pilot import Pilot
    from gcs.handover import Flight

log = logging.getLogger("deckhand.survey")

PlaceAntenna = Callable[[int | None], None]
SetMotion = Callable[[bool], None]


class SurveyRefused(Exception):
    """No survey may be uploaded now (one line: "survey refused: ...")."""


class NoDatabase(Exception):
    """The service has no database to save in or read from."""


def next_survey_id(current: int) -> int:
    """The id after ``current``, within the 1..255 that STATUS can report."""
    return current % 255 + 1


class SurveyService:
    """Saved surveys and their upload on one platform link of a station."""

    def __init__(
        self,
        station: Station,
        engine: Engine | None,
        platform_link: str = "platform",
        flight: Flight | None = None,
        *,
        pilot: Pilot | None = None,
        resend_s: float = 1.0,
        tick_s: float = 0.1,
    ) -> None:
        self.station = station
        self.engine = engine
        self.platform_link = platform_link
        self.flight = flight
        self.pilot = pilot
        self.resend_s = resend_s
        self.tick_s = tick_s
        #: Uploads asked for with ``upload`` (the guided survey's is its workflow's), newest last.
        self.uploads: list[Upload] = []
        self.workflow: SurveyWorkflow | None = None
        self.last_status: Status | None = None
        self.sent = 0  # SURVEY frames sent
        self._set_motion: SetMotion | None = None
        self._attended = False  # the operator is on the guided survey (the platform held)
        self._holding = False
        self._told: set[int] = set()  # ids of the uploads whose answer was handled
        self._answered: dict[int, asyncio.Future[bool]] = {}
        self._tasks: list[asyncio.Task[None]] = []
        self._sub: Subscription | None = None
        self._wf_saved: SavedSurvey | None = None

    # --- life cycle -----------------------------------------------------------------------

    def start(self) -> None:
        """Subscribe to the platform link and start the send timer on the running loop."""
        if self._tasks:
            return
        self._sub = self.station.subscribe(
            "survey", maxsize=1024, kinds=[PlatformMessage], links=[self.platform_link]
        )
        loop = asyncio.get_running_loop()
        self._tasks = [
            loop.create_task(self._consume(), name="survey-events"),
            loop.create_task(every(self.tick_s, self._tick, catch_up=False), name="survey-tick"),
        ]

    async def stop(self) -> None:
        """End the tasks and the subscription; uploads still unanswered stay unanswered."""
        if self._sub is not None:
            self._sub.close()
            self._sub = None
        for task in self._tasks:
            task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task
        self._tasks = []
        for fut in self._answered.values():
            if not fut.done():
                fut.set_result(False)
        self._hold(False)

    def now(self) -> float:
        return self.station.now()

    # --- storage --------------------------------------------------------------------------

    def _engine(self) -> Engine:
        if self.engine is None:
            raise NoDatabase("no database")
        return self.engine

    def saved(self) -> list[SavedSurvey]:
        """Every saved survey, oldest first."""
        with self._engine().connect() as conn:
            return store.list_surveys(conn)

    def latest(self) -> SavedSurvey | None:
        with self._engine().connect() as conn:
            return store.load_survey(conn)

    def load(self, version: int) -> SavedSurvey | None:
        """A saved survey by its id (the version ``saved`` lists), or None."""
        with self._engine().connect() as conn:
            return store.load_survey(conn, version)

    def next_id(self) -> int:
        """The survey id a new survey gets: after the pilot's, else after the newest saved."""
        if self.pilot is not None and self.pilot.survey is not None:
            return next_survey_id(self.pilot.survey.survey_id)
        latest = self.latest() if self.engine is not None else None
        return next_survey_id(latest.survey_id if latest is not None else 0)

    def import_offsets(
        self, offsets: Sequence[tuple[float, float]], source: str, survey_id: int | None = None
    ) -> SavedSurvey:
        """Store offsets from a file as a new version (the caller checked them)."""
        engine = self._engine()
        sid = self.next_id() if survey_id is None else survey_id
        with engine.begin() as conn:
            return store.save_offsets(
                conn, survey_id=sid, offsets=offsets, created_at_s=self._wall(), notes=source
            )

    def save_workflow(self, wf: SurveyWorkflow, session_id: int | None = None) -> SavedSurvey:
        """Store a finished guided survey (marks, spreads, offsets) as a new version."""
        assert wf.offsets is not None and wf.heading0_deg is not None and 0 in wf.marks
        with self._engine().begin() as conn:
            saved = store.save_survey(
                conn, survey_id=wf.survey_id, reference=wf.marks[0], heading0_deg=wf.heading0_deg,
                points=[wf.marks[i] for i in range(1, 9)], offsets=wf.offsets,
                created_at_s=self._wall(), session_id=session_id,
            )  # fmt: skip
        if wf is self.workflow:
            self._wf_saved = saved
        return saved

    def _wall(self) -> float:
        """Epoch seconds for a new row (storage works without a running station too)."""
        return time.time()

    # --- upload ---------------------------------------------------------------------------

    def refusal(self) -> str | None:
        """Why no survey may start or be uploaded now, as one line, or None when it may."""
        why = self.flight.survey_refusal() if self.flight is not None else None
        return None if why is None else f"survey refused: {why}"

    def upload(self, survey: Survey, version: int | None = None) -> Upload:
        """Start sending ``survey`` (re-sent until answered); raises ``SurveyRefused``.

        An upload still going is cancelled: the platform holds one survey.
        """
        flying = self.pilot.survey if self.pilot is not None else None
        refused = self.refusal()
        if refused is not None and survey != flying:
            raise SurveyRefused(refused)
        for old in self.uploads:
            old.cancelled = old.cancelled or not old.answered
        up = Upload(survey, self.resend_s, version)
        self.uploads = [*self.uploads[-7:], up]
        return up

    async def wait(self, upload: Upload, timeout_s: float) -> bool:
        """Wait (on the loop's clock, at most ``timeout_s``) for the platform to answer;
        True if it accepted the survey."""
        if not upload.finished:
            fut = self._answered.setdefault(id(upload), asyncio.get_running_loop().create_future())
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(asyncio.shield(fut), timeout_s)
        return upload.accepted

    def _active(self) -> list[Upload]:
        ups = [u for u in self.uploads if not u.finished]
        wf = self.workflow
        if wf is not None and wf.upload is not None and not wf.upload.finished:
            ups.append(wf.upload)
        return ups

    # --- the guided survey ----------------------------------------------------------------

    def guided(
        self,
        *,
        place_antenna: PlaceAntenna | None = None,
        set_motion: SetMotion | None = None,
        duration_s: float = 10.0,
    ) -> SurveyWorkflow:
        """A new guided survey, fed and sent for by this service (the previous one dropped).

        ``set_motion`` (a simulated platform) holds the platform still while the operator
        works on the survey (``attend``) and lets it go when the platform uses the new survey,
        or while the survey is refused.
        """
        self.workflow = SurveyWorkflow(
            self.next_id(), duration_s, self.resend_s, place_antenna=place_antenna,
            refusal=self.refusal,
        )  # fmt: skip
        self._set_motion = set_motion
        self._attended = False
        self._wf_saved = None
        return self.workflow

    def attend(self) -> None:
        """The operator works on the guided survey now: hold the platform (see ``guided``)."""
        self._attended = True
        self._update_hold()

    def _update_hold(self) -> None:
        wf = self.workflow
        self._hold(
            self._attended and wf is not None and wf.step != "done" and self.refusal() is None
        )

    def _hold(self, hold: bool) -> None:
        if self._set_motion is not None and hold != self._holding:
            self._holding = hold
            self._set_motion(not hold)

    # --- the platform's messages and the timer --------------------------------------------

    async def _consume(self) -> None:
        sub = self._sub
        assert sub is not None
        while True:
            try:
                first = await sub.get()
            except StopAsyncIteration:
                return
            for event in (first, *sub.drain()):
                if isinstance(event, PlatformMessage):
                    self._guarded(self.on_platform, event.msg, event.t)

    def _guarded(self, fn: Callable[[object, float], None], msg: object, t: float) -> None:
        try:
            fn(msg, t)
        except Exception:  # one bad step must not end the uploads
            log.exception("survey service: handling %s", type(msg).__name__)

    def on_platform(self, msg: object, t: float) -> None:
        """One platform message: the workflow's, then every upload's answer."""
        wf = self.workflow
        if isinstance(msg, Targets):
            if wf is not None:
                wf.on_targets(msg, t)
        elif isinstance(msg, Status):
            self.last_status = msg
            if wf is not None:
                wf.on_status(msg, t)
            for up in self.uploads:
                up.on_status(msg)
            self._keep_pilot_survey(msg)
        elif isinstance(msg, Ack):
            if wf is not None:
                wf.on_ack(msg, t)
            for up in self.uploads:
                up.on_ack(msg, t)
        self._settle(t)

    def _keep_pilot_survey(self, status: Status) -> None:
        """Upload the pilot's survey when the platform's STATUS shows it lacks it."""
        survey = self.pilot.survey if self.pilot is not None else None
        if survey is None or (status.survey_loaded and status.survey_id == survey.survey_id & 0xFF):
            return
        if any(u.survey == survey and (not u.finished or u.ack_result) for u in self.uploads):
            return  # going, or rejected (a one-time alarm below): not again every STATUS
        if self._active():
            return  # another upload (a new survey) goes first
        self.upload(survey)

    def _tick(self, now: float) -> None:
        try:
            self._send_due(now)
            self._update_hold()
        except Exception:
            log.exception("survey service: sending")

    def _send_due(self, now: float) -> None:
        wf = self.workflow
        if wf is not None and self.refusal() is None:
            self._version_of(wf)
            msg = wf.due(now)
            seq = None if msg is None else self._send(msg)
            if seq is not None:
                wf.sent(seq, now)
                self._uploaded(wf.upload, now)
        for up in self.uploads:
            msg = up.due(now)
            seq = None if msg is None else self._send(msg)
            if seq is not None:
                up.sent(seq, now)
                self._uploaded(up, now)

    def _version_of(self, wf: SurveyWorkflow) -> None:
        """The guided survey's upload is of the version saved with the same offsets."""
        up, saved = wf.upload, self._wf_saved
        if up is None or up.version is not None or saved is None:
            return
        if saved.survey_id == up.survey.survey_id and saved.offsets == up.survey.offsets:
            up.version = saved.version

    def _send(self, msg: Survey) -> int | None:
        seq = self.station.send_platform(self.platform_link, msg)
        if seq is not None:
            self.sent += 1
        return seq

    def _uploaded(self, up: Upload | None, now: float) -> None:
        if up is None or up.tries != 1:
            return
        self._note("info", "survey upload", f"survey id {up.survey.survey_id}")
        if up.version is not None and self.engine is not None:
            with self.engine.begin() as conn:
                store.mark_uploaded(conn, up.version, self.station.wall_time(now))

    def _settle(self, t: float) -> None:
        """Handle each upload's answer once: storage, the pilot, whoever waits."""
        wf = self.workflow
        ups = [*self.uploads, *([wf.upload] if wf is not None and wf.upload else [])]
        for up in ups:
            if not up.answered or id(up) in self._told:
                continue
            self._told.add(id(up))
            self._answer(up, t)
            fut = self._answered.pop(id(up), None)
            if fut is not None and not fut.done():
                fut.set_result(up.accepted)

    def _answer(self, up: Upload, t: float) -> None:
        sid = up.survey.survey_id
        if up.ack_result is not None and up.version is not None and self.engine is not None:
            with self.engine.begin() as conn:
                store.mark_acked(conn, up.version, self.station.wall_time(t), up.ack_result)
        if not up.accepted:
            self._note("alarm", "survey rejected", f"survey id {sid}: result {up.ack_result}")
            return
        pilot = self.pilot
        if pilot is not None and pilot.survey != up.survey:
            pilot.set_survey(up.survey)

    def _note(self, kind: RecordKind, name: str, detail: str) -> None:
        log.info("%s: %s", name, detail)
        if self.pilot is not None:
            self.pilot.note(Record(self.station.now(), kind, name, detail))
