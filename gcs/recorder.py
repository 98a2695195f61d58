"""The recorder: station events in, batched bulk inserts out, off the links' path.

Events are turned into row dicts as they arrive (cheap) and buffered; every
``commit_interval_s`` (0.2 s by default, so never more than 250 ms between commits) the
buffers are swapped and written in one transaction with SQLAlchemy Core ``executemany``
inserts, in a dedicated worker thread that owns its own connection. The event loop never
waits on the database. After a SIGKILL the database holds every committed batch: at most the
last interval is lost. A failed write (database locked, disk full) keeps its rows for the
next attempt and is counted. What waits is bounded (``gcs.storage.backlog``: at most
``max_backlog_rows`` rows and ``max_backlog_s`` seconds, plus the batch being written); past
that the oldest raw chunks are shed first, counted by table, logged once, and stored as a
``recorder.shed`` event when the database takes rows again. ``lost_rows`` says what a session
did not get: nothing is dropped silently.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections import defaultdict, deque
from collections.abc import AsyncIterator, Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from enum import Enum
from typing import Any, TypeVar

from sqlalchemy import Connection, Engine, Table, exc, insert

from bridge.station.link_spec import LinkSpec
from gcs.storage.backlog import MAX_BACKLOG_ROWS, MAX_BACKLOG_S, Backlog, Episode, Tables
from gcs.storage.bulk import bulk_insert
from gcs.storage.convert import Row, event_row, platform_rows
from gcs.storage.convert_mavlink import MavMessage, vehicle_rows
from gcs.storage.db import describe_error
from gcs.storage.models import Base
from gcs.storage.sessions import create_session, end_session
from protocol import Ack, Status, Survey, Targets

_T = TypeVar("_T")
log = logging.getLogger("deckhand.recorder")
COMMIT_INTERVAL_S = 0.2
Batch = Tables


class Recorder:
    """Writes one session. Feed it with ``consume(station.subscribe(...))`` or the methods."""

    def __init__(
        self,
        engine: Engine,
        links: Sequence[LinkSpec] = (),
        *,
        source: str = "log",
        notes: str | None = None,
        commit_interval_s: float = COMMIT_INTERVAL_S,
        epoch: Callable[[], float] = time.time,
        record_raw: bool = True,
        max_backlog_rows: int = MAX_BACKLOG_ROWS,
        max_backlog_s: float = MAX_BACKLOG_S,
    ) -> None:
        self.engine = engine
        self.links = tuple(links)
        self.source = source
        self.notes = notes
        self.commit_interval_s = commit_interval_s
        self._epoch = epoch
        self.record_raw = record_raw
        self.session_id = -1
        self.rows_written: dict[str, int] = defaultdict(int)
        self.commits = 0
        self.write_errors = 0
        self.rows_rejected = 0
        self.last_error: str | None = None
        #: False when the session row could not be marked ended at close.
        self.session_closed = False
        self.backlog = Backlog(max_backlog_rows, max_backlog_s)
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="deckhand-recorder")
        self._conn: Connection | None = None
        self._task: asyncio.Task[None] | None = None
        self._closing = False
        #: Called at the start of every flush: a feeder hands over what it has queued, so a
        #: commit holds everything that arrived up to it (gcs.live_recording uses this).
        self.pre_flush: Callable[[], None] | None = None
        self._wake: asyncio.Future[None] | None = None
        self._tables: dict[str, Table] = dict(Base.metadata.tables)

    # --- life cycle -------------------------------------------------------------------------

    async def start(self) -> int:
        """Open the worker's connection, create the session row, start the commit timer."""
        self.session_id = await self._in_worker(self._open)
        self._task = asyncio.create_task(self._commit_loop(), name="recorder-commits")
        log.info("recording session=%d links=%d", self.session_id, len(self.links))
        return self.session_id

    def _open(self) -> int:
        self._conn = self.engine.connect()
        with self._conn.begin():
            return create_session(
                self._conn, self._epoch(), self.links, source=self.source, notes=self.notes
            )

    async def close(self) -> None:
        """Flush what is buffered, mark the session ended, release the connection."""
        self._closing = True
        if self._wake is not None:
            _resolve(self._wake)
        if self._task is not None:
            await self._task  # its last round flushes; a write in flight is never cut off
            self._task = None
        await self.flush()
        if self.pending_rows:
            log.error("closing with rows unwritten rows=%d", self.pending_rows)
        if self._conn is not None:
            try:
                await self._in_worker(self._finish)
                self.session_closed = True
            except exc.SQLAlchemyError as e:
                self.last_error = describe_error(e)
                log.error("session not closed error=%r", self.last_error)
                await self._in_worker(self._abandon)
        self._pool.shutdown(wait=True)
        log.info("closed session=%d rows=%d", self.session_id, self.total_rows)

    def _finish(self) -> None:
        assert self._conn is not None
        with self._conn.begin():
            end_session(self._conn, self.session_id, self._epoch())
        self._conn.close()
        self._conn = None

    def _abandon(self) -> None:
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    async def __aenter__(self) -> Recorder:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    # --- input ------------------------------------------------------------------------------

    def raw(self, link: str, t_s: float, data: bytes, outgoing: bool = False) -> None:
        if not self.record_raw:
            return
        self.backlog.put(
            "raw_chunks",
            {
                "session_id": self.session_id,
                "link": link,
                "t_s": t_s,
                "outgoing": outgoing,
                "data": bytes(data),
            },
        )

    def platform(self, link: str, t_s: float, msg: Targets | Status | Survey | Ack) -> None:
        table, row = platform_rows(self.session_id, link, t_s, msg)
        self.backlog.put(table, row)

    def vehicle(self, link: str, t_s: float, msg: MavMessage, trusted: bool = True) -> None:
        """A MAVLink message: always in vehicle_messages; in the typed tables only when the
        station trusted it (the pinned vehicle's, with valid values)."""
        if msg.get_type() == "BAD_DATA":
            return  # its bytes are in raw_chunks; there is nothing decoded to keep
        for table, row in vehicle_rows(self.session_id, link, t_s, msg, typed=trusted):
            self.backlog.put(table, row)

    def event(
        self, t_s: float, kind: str, source: str, detail: Mapping[str, Any] | None = None
    ) -> None:
        """Any event: a link change, a mission state, an alarm, an operator action."""
        self.backlog.put("events", event_row(self.session_id, t_s, kind, source, detail))

    def add(self, item: object, to_epoch: Callable[[float], float]) -> None:
        """One station event (RawChunk, PlatformMessage, VehicleMessage, LinkEvent, ...)."""
        t_s = to_epoch(item.t)  # type: ignore[attr-defined]
        link = getattr(item, "link", "")
        if hasattr(item, "data"):
            self.raw(link, t_s, item.data, bool(getattr(item, "outgoing", False)))
        elif hasattr(item, "msg"):
            msg = item.msg
            if isinstance(msg, Targets | Status | Survey | Ack):
                self.platform(link, t_s, msg)
            else:
                self.vehicle(link, t_s, msg, bool(getattr(item, "trusted", True)))
        elif hasattr(item, "kind"):
            kind = item.kind.value if isinstance(item.kind, Enum) else str(item.kind)
            detail = getattr(item, "detail", None)
            detail = detail if isinstance(detail, Mapping) or detail is None else {"text": detail}
            gap_s = getattr(item, "gap_s", None)
            if gap_s is not None:  # a station's silent / active: the gap's length as a number
                detail = {**(detail or {}), "gap_s": gap_s}
            self.event(t_s, f"link.{kind}", link, detail)

    async def consume(
        self, events: AsyncIterator[object], to_epoch: Callable[[float], float]
    ) -> None:
        """Record everything an async iterator yields, until it ends or is cancelled."""
        async for item in events:
            self.add(item, to_epoch)

    # --- output -----------------------------------------------------------------------------

    @property
    def pending_rows(self) -> int:
        return self.backlog.size

    @property
    def rows_shed(self) -> dict[str, int]:
        """Rows shed from the full backlog, by table."""
        return self.backlog.shed

    def lost_rows(self) -> dict[str, int]:
        """What did not reach the database: shed, refused by the schema, unwritten (at close)."""
        lost = {
            "shed": self.backlog.total_shed,
            "refused": self.rows_rejected,
            "unwritten": self.pending_rows,
        }
        return {k: v for k, v in lost.items() if v}

    @property
    def total_rows(self) -> int:
        return sum(self.rows_written.values())

    async def flush(self) -> None:
        """Write everything buffered now, in one transaction, in the worker thread."""
        if self.pre_flush is not None:
            self.pre_flush()
        now = asyncio.get_running_loop().time()
        self.backlog.trim(now)
        if not self.pending_rows or self._conn is None:
            return
        batch = self.backlog.take()
        episode = self.backlog.take_episode()
        if episode is not None:
            batch.setdefault("events", deque()).append(self._shed_event(episode))
        try:
            written = await self._in_worker(self._write, batch)
        except exc.SQLAlchemyError as e:  # the database refused: keep the rows, retry later
            self.write_errors += 1
            self.last_error = describe_error(e)
            if episode is not None:
                batch["events"].pop()
                self.backlog.restore_episode(episode)
            kept = sum(len(rows) for rows in batch.values())
            log.error("write failed error=%r rows_kept=%d", self.last_error, kept)
            self.backlog.give_back(batch, asyncio.get_running_loop().time())
            return
        for table, n in written.items():
            self.rows_written[table] += n
        self.commits += 1
        self.backlog.written()
        if episode is not None:
            log.warning("writing again after shedding rows_shed=%s", dict(episode.rows))

    def _shed_event(self, episode: Episode) -> Row:
        """A ``recorder.shed`` event: where the session has a hole, and how big it is."""
        detail = {
            **episode.detail(),
            "max_backlog_rows": self.backlog.max_rows,
            "max_backlog_s": self.backlog.max_s,
        }
        t_s = self.backlog.newest_t_s
        return event_row(self.session_id, t_s, "recorder.shed", "recorder", detail)

    def _write(self, batch: Batch) -> dict[str, int]:
        """One transaction; a row the schema refuses sends the batch down the salvage path."""
        conn = self._conn
        assert conn is not None
        try:
            with conn.begin():
                for table, rows in batch.items():
                    bulk_insert(conn, self._tables[table], rows)
        except (exc.IntegrityError, exc.DataError) as e:
            log.error("batch refused error=%r: writing row by row", describe_error(e))
            return self._salvage(conn, batch)
        return {table: len(rows) for table, rows in batch.items()}

    def _salvage(self, conn: Connection, batch: Batch) -> dict[str, int]:
        """Row by row, each in a savepoint: keep every good row, count and log the bad ones."""
        written: dict[str, int] = defaultdict(int)
        with conn.begin():
            for table, rows in batch.items():
                for row in rows:
                    try:
                        with conn.begin_nested():
                            conn.execute(insert(self._tables[table]), row)
                        written[table] += 1
                    except (exc.IntegrityError, exc.DataError) as e:
                        self.rows_rejected += 1
                        log.error("row rejected table=%s error=%r", table, describe_error(e))
        return written

    async def _commit_loop(self) -> None:
        loop = asyncio.get_running_loop()
        due = loop.time()
        while not self._closing:
            due = max(due + self.commit_interval_s, loop.time())  # a period, not a pause
            self._wake = wake = loop.create_future()
            timer = loop.call_at(due, _resolve, wake)
            await wake  # the timer, or close()
            timer.cancel()
            await self.flush()

    async def _in_worker(self, fn: Callable[..., _T], *args: Any) -> _T:
        return await asyncio.get_running_loop().run_in_executor(self._pool, fn, *args)


def _resolve(future: asyncio.Future[None]) -> None:
    if not future.done():
        future.set_result(None)
