"""Importing a raw capture: the whole-capture decoder's messages into a new session.

A capture file holds bytes but no arrival times, so the import gives it a byte clock: the
bytes are taken to have arrived at ``byte_rate`` bytes per second from the session's start
(default 1,140 B/s, TARGETS at the nominal 20 Hz), cut into raw chunks of 0.25 s each,
and the decoded messages are spread evenly over the same span. Replaying an imported session
therefore re-emits it at the nominal link rate. Everything goes in one transaction: a failed
import leaves no half session behind. The decoder's counts are kept as an ``import.stats``
event.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from itertools import islice
from typing import Any

from sqlalchemy import Connection, Engine, insert

from gcs.storage.bulk import bulk_insert, bulk_insert_values
from gcs.storage.convert import (
    TARGETS_KEYS,
    Row,
    event_row,
    other_platform_event,
    status_row,
    targets_tuple,
)
from gcs.storage.models import Base
from gcs.storage.sessions import LinkSpec, create_session, end_session
from protocol import Ack, Decoder, DecoderStats, Message, Status, Survey, Targets

NOMINAL_BYTE_RATE = 57 * 20  # TARGETS at 20 Hz
CHUNK_S = 0.25
BATCH_ROWS = 20_000


def decode_all(data: bytes) -> tuple[list[Message], DecoderStats]:
    """The whole-capture decoder (numpy); the streaming Decoder where it is missing."""
    try:
        from protocol.capture import decode_capture
    except ImportError:
        decoder = Decoder()
        messages = decoder.feed(data)
        messages += decoder.finish()
        return messages, decoder.stats
    return decode_capture(data)


@dataclass(frozen=True, slots=True)
class ImportResult:
    session_id: int
    stats: DecoderStats
    rows: dict[str, int]
    duration_s: float


def _chunks(session_id: int, link: str, t0: float, data: bytes, rate: float) -> Iterator[Row]:
    size = max(64, round(rate * CHUNK_S))
    for off in range(0, len(data), size):
        piece = data[off : off + size]
        yield {
            "session_id": session_id,
            "link": link,
            "t_s": t0 + (off + len(piece)) / rate,
            "outgoing": False,
            "data": piece,
        }


def _insert_messages(
    conn: Connection,
    session_id: int,
    link: str,
    t0: float,
    span_s: float,
    messages: list[Message],
    progress: Callable[[int], None],
) -> dict[str, int]:
    """All the messages in batches, message k of n stamped at t0 + span * (k + 1) / n."""
    n = len(messages)
    tables = Base.metadata.tables
    counts = {"targets": 0, "statuses": 0, "events": 0}
    for start in range(0, n, BATCH_ROWS):
        targets: list[tuple[Any, ...]] = []
        statuses: list[Row] = []
        events: list[Row] = []
        for k in range(start, min(n, start + BATCH_ROWS)):
            m = messages[k]
            t = t0 + span_s * (k + 1) / n
            if isinstance(m, Targets):
                targets.append(targets_tuple(session_id, link, t, m))
            elif isinstance(m, Status):
                statuses.append(status_row(session_id, link, t, m))
            elif isinstance(m, Survey | Ack):
                events.append(other_platform_event(session_id, link, t, m))
        bulk_insert_values(conn, tables["targets"], TARGETS_KEYS, targets)
        bulk_insert(conn, tables["statuses"], statuses)
        bulk_insert(conn, tables["events"], events)
        counts["targets"] += len(targets)
        counts["statuses"] += len(statuses)
        counts["events"] += len(events)
        progress(len(targets) + len(statuses) + len(events))
    return counts


def _insert_batched(
    conn: Connection, table: str, rows: Iterable[Row], progress: Callable[[int], None]
) -> int:
    it = iter(rows)
    total = 0
    target = Base.metadata.tables[table]
    while batch := list(islice(it, BATCH_ROWS)):
        bulk_insert(conn, target, batch)
        total += len(batch)
        progress(len(batch))
    return total


def import_capture(
    engine: Engine,
    data: bytes,
    *,
    source_name: str,
    started_at_s: float,
    byte_rate: float = NOMINAL_BYTE_RATE,
    link: str = "platform",
    progress: Callable[[int], None] = lambda n: None,
) -> ImportResult:
    """Decode ``data`` and store it as a new session; ``progress(n)`` after each batch."""
    if byte_rate <= 0:
        raise ValueError(f"byte rate must be positive, got {byte_rate}")
    messages, stats = decode_all(data)
    span_s = len(data) / byte_rate
    with engine.begin() as conn:
        spec = LinkSpec(link, "platform", f"file:{source_name}")
        sid = create_session(
            conn, started_at_s, [spec], source="import", notes=f"imported {source_name}"
        )
        raw = _insert_batched(
            conn, "raw_chunks", _chunks(sid, link, started_at_s, data, byte_rate), progress
        )
        rows = _insert_messages(conn, sid, link, started_at_s, span_s, messages, progress)
        rows["raw_chunks"] = raw
        detail: dict[str, Any] = {"source": source_name, **stats.as_dict()}
        conn.execute(
            insert(Base.metadata.tables["events"]),
            [event_row(sid, started_at_s + span_s, "import.stats", "import", detail)],
        )
        rows["events"] += 1
        end_session(conn, sid, started_at_s + span_s)
    return ImportResult(sid, stats, rows, span_s)
