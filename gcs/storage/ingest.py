"""Importing a raw capture: the whole-capture decoder's messages into a new session.

A capture file holds bytes but no arrival times, so the import gives it a byte clock: the
bytes are taken to have arrived at ``byte_rate`` bytes per second from the session's start
(default 1,140 B/s, TARGETS at the nominal 20 Hz), cut into raw chunks of 0.25 s each,
and the decoded messages are spread evenly over the same span. A capture without a single
message (``EmptyCapture``) makes no session. Replaying an imported session
therefore re-emits it at the nominal link rate. Everything goes in one transaction: a failed
import leaves no half session behind. The decoder's counts are kept as an ``import.stats``
event.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from itertools import islice, repeat
from typing import Any

import numpy as np
from sqlalchemy import Connection, Engine, insert

from bridge.station.link_spec import LinkSpec
from gcs.storage.bulk import bulk_insert, bulk_insert_values
from gcs.storage.convert import TARGETS_KEYS, Row, event_row, other_platform_event
from gcs.storage.models import Base
from gcs.storage.sessions import create_session, end_session
from protocol import Ack, DecoderStats, Survey
from protocol.capture import decode_capture_columns
from protocol.capture_columns import CaptureColumns
from protocol.columns import as_lists

NOMINAL_BYTE_RATE = 57 * 20  # TARGETS at 20 Hz
CHUNK_S = 0.25
BATCH_ROWS = 20_000


class EmptyCapture(ValueError):
    """A capture in which the decoder found no platform-link message: nothing is imported."""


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


def _stamps(table: Any, t0: float, span_s: float, n: int) -> list[float]:
    """Message k of n stamped at t0 + span * (k + 1) / n (the same floats as in Python)."""
    return list((t0 + span_s * (table["index"] + 1) / n).tolist())


def _insert_messages(
    conn: Connection,
    session_id: int,
    link: str,
    t0: float,
    span_s: float,
    cols: CaptureColumns,
    progress: Callable[[int], None],
) -> dict[str, int]:
    """The decoded columns in batches, straight into rows: no message objects on the way."""
    n = len(cols)
    tables = Base.metadata.tables
    counts = {"targets": 0, "statuses": 0, "events": 0}
    tg = cols.targets
    if len(tg):
        values = [tg[name].tolist() for name in TARGETS_KEYS[3:]]
        params = list(zip(repeat(session_id), repeat(link), _stamps(tg, t0, span_s, n), *values))
        for start in range(0, len(params), BATCH_ROWS):
            batch = params[start : start + BATCH_ROWS]
            bulk_insert_values(conn, tables["targets"], TARGETS_KEYS, batch)
            progress(len(batch))
        counts["targets"] = len(params)
    st = cols.statuses
    if len(st):
        lists = as_lists(st)
        names = [k for k in lists if k not in ("index", "offset")]
        keys = ("session_id", "link", "t_s", *names)
        stamps = _stamps(st, t0, span_s, n)
        rows = (
            dict(zip(keys, (session_id, link, *v), strict=True))
            for v in zip(stamps, *(lists[k] for k in names), strict=True)
        )
        counts["statuses"] = _insert_batched(conn, "statuses", rows, progress)
    others = np.concatenate([cols.surveys["index"], cols.acks["index"]]).tolist()
    events = []
    for k in sorted(others):
        m = cols[k]
        assert isinstance(m, Survey | Ack)
        events.append(other_platform_event(session_id, link, t0 + span_s * (k + 1) / n, m))
    bulk_insert(conn, tables["events"], events)
    counts["events"] = len(events)
    progress(len(events))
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
    cols = decode_capture_columns(data)
    stats = cols.stats
    if stats.total_messages == 0:
        raise EmptyCapture(
            f"no platform-link message in {len(data)} bytes "
            f"(crc_errors {stats.crc_errors}, bad_headers {stats.bad_headers}, "
            f"invalid_values {stats.invalid_values}, bytes_discarded {stats.bytes_discarded}): "
            "nothing imported"
        )
    span_s = len(data) / byte_rate
    with engine.begin() as conn:
        spec = LinkSpec(link, f"file:{source_name}", "platform")
        sid = create_session(
            conn, started_at_s, [spec], source="import", notes=f"imported {source_name}"
        )
        raw = _insert_batched(
            conn, "raw_chunks", _chunks(sid, link, started_at_s, data, byte_rate), progress
        )
        rows = _insert_messages(conn, sid, link, started_at_s, span_s, cols, progress)
        rows["raw_chunks"] = raw
        detail: dict[str, Any] = {"source": source_name, **stats.as_dict()}
        conn.execute(
            insert(Base.metadata.tables["events"]),
            [event_row(sid, started_at_s + span_s, "import.stats", "import", detail)],
        )
        rows["events"] += 1
        end_session(conn, sid, started_at_s + span_s)
    return ImportResult(sid, stats, rows, span_s)
