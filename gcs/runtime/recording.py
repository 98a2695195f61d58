"""The runtime's recording: the recorder on a station, plus the mission's events when it flies.

``MissionRecording`` starts a ``Recorder`` session on an engine, records every station event
(``gcs.live_recording.record``: the links' own events from before the station opens, since it
subscribes when it is made), and, once ``attach``-ed to a pilot, stores each of the pilot's
records (state changes, alarms, notes, operator actions) in the events table as
``mission.<kind>`` from source ``mission``. Every stamp, the session's own start and end
included, is the station's clock (``Station.wall_time``): the run's, real or virtual. Every
front end records through it (``log`` without a pilot). ``latest_survey`` reads the newest
saved survey for the pilot.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Sequence
from typing import Any

from sqlalchemy import Engine, select

from bridge.mission import Record
from bridge.pilot.pilot import Pilot
from bridge.station.link_spec import LinkSpec
from bridge.station.station import Station
from gcs.live_recording import Recording, loss_line, record
from gcs.recorder import Recorder
from gcs.storage.backlog import MAX_BACKLOG_ROWS, MAX_BACKLOG_S
from gcs.storage.models_vehicle import SurveyPointRow, SurveyRow
from protocol import Survey


def mission_event_detail(rec: Record) -> dict[str, Any]:
    return {"name": rec.name, "detail": rec.detail, "loop_time_s": rec.time_s}


class _Gate:
    """A subscription that lets events go (without recording them) while recording is off."""

    def __init__(self, sub: Any) -> None:
        self.sub = sub
        self.enabled = True
        self.skipped = 0

    async def get(self) -> Any:
        while True:
            event = await self.sub.get()
            if self.enabled:
                return event
            self.skipped += 1

    def drain(self) -> list[Any]:
        events: list[Any] = self.sub.drain()
        if self.enabled:
            return events
        self.skipped += len(events)
        return []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.sub, name)  # closed, dropped, close, qsize...


class MissionRecording:
    """One recorded session of a station and its pilot; recording can be paused (``toggle``)."""

    def __init__(
        self,
        engine: Engine,
        station: Station,
        links: Sequence[LinkSpec],
        *,
        source: str,
        notes: str | None = None,
        commit_interval_s: float = 0.2,
        record_raw: bool = True,
        queue_size: int = 100_000,
        status_interval_s: float = 5.0,
        max_backlog_rows: int = MAX_BACKLOG_ROWS,
        max_backlog_s: float = MAX_BACKLOG_S,
    ) -> None:
        self.station = station
        self.recorder = Recorder(
            engine,
            links,
            source=source,
            notes=notes,
            commit_interval_s=commit_interval_s,
            record_raw=record_raw,
            max_backlog_rows=max_backlog_rows,
            max_backlog_s=max_backlog_s,
            epoch=self._now,
        )
        self._queue_size = queue_size
        self._status_s = status_interval_s
        self._sub = _Gate(station.subscribe("recorder", maxsize=queue_size))
        self._stop = asyncio.Event()
        self._task: asyncio.Task[Recording] | None = None
        self.started = False
        #: What ``record`` did (its status line), once closed.
        self.result: Recording | None = None
        self._pilot: Pilot | None = None

    def _now(self) -> float:
        """The run's own clock as epoch seconds: the session's start and end are stamped on it,
        as every row is, so on the virtual clock a session lasts as long as its tlog."""
        return self.station.wall_time(self.station.now())

    def attach(self, pilot: Pilot) -> None:
        """Store the pilot's records as events; its latency goes on the status line."""
        pilot.add_listener(self.on_record)
        self._pilot = pilot

    def status_extra(self) -> str:
        """The pilot's part of the status line: the platform link's latency flown with."""
        if self._pilot is None:
            return ""
        g = self._pilot.mission.guidance
        source = "estimated" if g.latency_estimated else "configured"
        return f" latency={g.latency_s:.3f}s({source})"

    @property
    def enabled(self) -> bool:
        return self._sub.enabled

    def toggle(self) -> bool:
        """Recording off or on again (stored as an event either way); the new state."""
        now = self.station.wall_time(self.station.now())
        if self.enabled:
            self.recorder.event(now, "recording.off", "operator", None)
        self._sub.enabled = not self._sub.enabled
        if self.enabled:
            self.recorder.event(now, "recording.on", "operator", {"skipped": self._sub.skipped})
        return self.enabled

    def on_record(self, rec: Record) -> None:
        if not self.enabled:
            return
        t = self.station.wall_time(rec.time_s)
        self.recorder.event(t, f"mission.{rec.kind}", "mission", mission_event_detail(rec))

    async def start(self) -> int:
        """Open the session and start recording (the station must be started)."""
        session = await self.recorder.start()
        self.started = True
        self._task = asyncio.create_task(
            record(
                self.station,
                self.recorder,
                self._stop,
                queue_size=self._queue_size,
                status_interval_s=self._status_s,
                subscription=self._sub,
                status_extra=self.status_extra,
            ),
            name="recording",
        )
        return session

    async def close(self) -> None:
        """Write what is queued and close the session (never started: let the subscription go)."""
        self._stop.set()
        if self._task is not None:
            with contextlib.suppress(asyncio.CancelledError):
                self.result = await self._task
            self._task = None
        if not self.started:
            self._sub.close()
            return
        await self.recorder.close()

    def loss_line(self) -> str | None:
        """What the session lost, in one line (after ``close``); None when nothing was."""
        return loss_line(self.recorder, int(self._sub.dropped))


def latest_survey(engine: Engine) -> Survey | None:
    """The newest saved survey (highest version) as a SURVEY message, or None."""
    with engine.connect() as conn:
        row = conn.execute(select(SurveyRow).order_by(SurveyRow.version.desc()).limit(1)).first()
        if row is None:
            return None
        points = conn.execute(
            select(SurveyPointRow.forward_m, SurveyPointRow.right_m)
            .where(SurveyPointRow.survey_row_id == row.id)
            .order_by(SurveyPointRow.point)
        ).all()
    return Survey(int(row.survey_id), tuple((float(f), float(r)) for f, r in points))
