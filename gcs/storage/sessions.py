"""Sessions: creating and closing them, listing them with their counts, reading them back."""

from __future__ import annotations

import socket
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from sqlalchemy import Connection, Table, func, insert, select, update

import gcs.storage.models_vehicle as mv
from bridge.station.link_spec import LinkSpec
from gcs import __version__
from gcs.storage import models as m
from gcs.storage.db import StorageError

#: Tables counted in a session summary, by the name the summary shows.
COUNTED: dict[str, Table] = {
    "raw_chunks": m.RawChunkRow.__table__,  # type: ignore[dict-item]
    "targets": m.TargetsRow.__table__,  # type: ignore[dict-item]
    "statuses": m.StatusRow.__table__,  # type: ignore[dict-item]
    "vehicle_messages": mv.VehicleMessageRow.__table__,  # type: ignore[dict-item]
    "events": m.EventRow.__table__,  # type: ignore[dict-item]
}
SESSIONS: Table = m.SessionRow.__table__  # type: ignore[assignment]
LINKS: Table = m.SessionLinkRow.__table__  # type: ignore[assignment]
RAW: Table = COUNTED["raw_chunks"]


@dataclass(frozen=True, slots=True)
class SessionSummary:
    id: int
    started_at_s: float
    ended_at_s: float | None
    last_t_s: float | None
    source: str
    software_version: str
    host: str | None
    links: tuple[LinkSpec, ...]
    counts: dict[str, int]

    @property
    def duration_s(self) -> float:
        end = self.ended_at_s if self.ended_at_s is not None else self.last_t_s
        return max(0.0, (end or self.started_at_s) - self.started_at_s)


def create_session(
    conn: Connection,
    started_at_s: float,
    links: Sequence[LinkSpec],
    *,
    source: str,
    notes: str | None = None,
) -> int:
    """Insert a session and its links (name, role, URL: a baud is not kept); the caller commits."""
    row = {
        "started_at_s": started_at_s,
        "source": source,
        "software_version": __version__,
        "host": socket.gethostname(),
        "notes": notes,
    }
    key = conn.execute(insert(SESSIONS).values(row)).inserted_primary_key
    assert key is not None
    session_id = int(key[0])
    if links:
        conn.execute(
            insert(LINKS),
            [
                {"session_id": session_id, "name": s.name, "role": s.role, "url": s.url}
                for s in links
            ],
        )
    return session_id


def end_session(conn: Connection, session_id: int, ended_at_s: float) -> None:
    conn.execute(update(SESSIONS).where(SESSIONS.c.id == session_id).values(ended_at_s=ended_at_s))


def session_links(conn: Connection, session_id: int) -> tuple[LinkSpec, ...]:
    rows = conn.execute(
        select(LINKS.c.name, LINKS.c.role, LINKS.c.url)
        .where(LINKS.c.session_id == session_id)
        .order_by(LINKS.c.id)
    )
    return tuple(LinkSpec(r.name, r.url, r.role) for r in rows)


def _counts(conn: Connection, session_id: int) -> dict[str, int]:
    return {
        name: int(
            conn.execute(
                select(func.count()).select_from(t).where(t.c.session_id == session_id)
            ).scalar_one()
        )
        for name, t in COUNTED.items()
    }


def summary(conn: Connection, session_id: int) -> SessionSummary:
    row = conn.execute(select(SESSIONS).where(SESSIONS.c.id == session_id)).one_or_none()
    if row is None:
        raise StorageError(f"no session {session_id} in this database (see `deckhand sessions`)")
    last = conn.execute(
        select(func.max(RAW.c.t_s)).where(RAW.c.session_id == session_id)
    ).scalar_one()
    return SessionSummary(
        row.id,
        row.started_at_s,
        row.ended_at_s,
        last,
        row.source,
        row.software_version,
        row.host,
        session_links(conn, session_id),
        _counts(conn, session_id),
    )


def list_sessions(conn: Connection) -> list[SessionSummary]:
    ids = conn.execute(select(SESSIONS.c.id).order_by(SESSIONS.c.id)).scalars().all()
    return [summary(conn, i) for i in ids]


def raw_chunks(
    conn: Connection,
    session_id: int,
    from_t_s: float | None = None,
    *,
    links: Sequence[str] | None = None,
    batch: int = 2000,
) -> Iterator[tuple[str, float, bytes]]:
    """(link, t_s, data) of the bytes received, in arrival order, streamed in batches."""
    for link, t_s, _outgoing, data in traffic(
        conn, session_id, from_t_s, links=links, both=False, batch=batch
    ):
        yield link, t_s, data


def traffic(
    conn: Connection,
    session_id: int,
    from_t_s: float | None = None,
    *,
    links: Sequence[str] | None = None,
    both: bool = True,
    batch: int = 2000,
) -> Iterator[tuple[str, float, bool, bytes]]:
    """(link, t_s, outgoing, data) of the bytes received and (``both``) sent, in the order
    they were recorded (time, then insertion), streamed in batches."""
    query = select(RAW.c.id, RAW.c.link, RAW.c.t_s, RAW.c.outgoing, RAW.c.data).where(
        RAW.c.session_id == session_id
    )
    if not both:
        query = query.where(RAW.c.outgoing.is_(False))
    if links is not None:
        query = query.where(RAW.c.link.in_(list(links)))
    if from_t_s is not None:
        query = query.where(RAW.c.t_s >= from_t_s)
    last_t, last_id = float("-inf"), -1
    while True:
        page = conn.execute(
            query.where((RAW.c.t_s > last_t) | ((RAW.c.t_s == last_t) & (RAW.c.id > last_id)))
            .order_by(RAW.c.t_s, RAW.c.id)
            .limit(batch)
        ).all()
        if not page:
            return
        for r in page:
            yield r.link, r.t_s, bool(r.outgoing), bytes(r.data)
        last_t, last_id = page[-1].t_s, page[-1].id
