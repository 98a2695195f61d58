"""Between protocol values and rows: the one place that knows both shapes.

Rows are plain dicts of column values (what SQLAlchemy Core bulk inserts take), so the
recorder never builds ORM objects on its hot path. ``*_from_row`` goes back to the protocol's
frozen values for replay, export and tests.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from protocol import Ack, Message, Status, Survey, Targets

Row = dict[str, Any]
LAT_COLS = tuple(f"lat{k}_deg" for k in range(1, 9))
LON_COLS = tuple(f"lon{k}_deg" for k in range(1, 9))
_POINT_COLS = tuple(c for pair in zip(LAT_COLS, LON_COLS, strict=True) for c in pair)


TARGETS_KEYS = (
    "session_id",
    "link",
    "t_s",
    "seq",
    *_POINT_COLS,
    "v_north_m_s",
    "v_east_m_s",
    "heading_deg",
)


def targets_tuple(session_id: int, link: str, t_s: float, m: Targets) -> tuple[Any, ...]:
    """A TARGETS row as values in ``TARGETS_KEYS`` order (the import's fast path)."""
    p = m.points
    return (
        session_id, link, t_s, m.seq,
        *p[0], *p[1], *p[2], *p[3], *p[4], *p[5], *p[6], *p[7],
        m.v_north_m_s, m.v_east_m_s, m.heading_deg,
    )  # fmt: skip


def targets_row(session_id: int, link: str, t_s: float, m: Targets) -> Row:
    return dict(zip(TARGETS_KEYS, targets_tuple(session_id, link, t_s, m), strict=True))


def targets_from_row(row: Mapping[str, Any]) -> Targets:
    points = tuple((row[a], row[b]) for a, b in zip(LAT_COLS, LON_COLS, strict=True))
    return Targets(points, row["v_north_m_s"], row["v_east_m_s"], row["heading_deg"], row["seq"])


_STATUS_FIELDS = (
    "antenna_lat_deg",
    "antenna_lon_deg",
    "antenna_alt_m",
    "takeoff_lat_deg",
    "takeoff_lon_deg",
    "gps_tow_ms",
    "fix_type",
    "satellites",
    "hdop",
    "flags",
    "survey_id",
)


def status_row(session_id: int, link: str, t_s: float, m: Status) -> Row:
    row: Row = {"session_id": session_id, "link": link, "t_s": t_s, "seq": m.seq}
    for name in _STATUS_FIELDS:
        row[name] = getattr(m, name)
    return row


def status_from_row(row: Mapping[str, Any]) -> Status:
    return Status(**{name: row[name] for name in _STATUS_FIELDS}, seq=row["seq"])


def other_platform_event(session_id: int, link: str, t_s: float, m: Survey | Ack) -> Row:
    """SURVEY and ACK seen on a platform link are kept as events (they are rare)."""
    if isinstance(m, Ack):
        detail: Row = {
            "seq": m.seq,
            "acked_msg_id": m.acked_msg_id,
            "acked_seq": m.acked_seq,
            "result": m.result,
        }
        return event_row(session_id, t_s, "platform.ack", link, detail)
    detail = {"seq": m.seq, "survey_id": m.survey_id, "offsets": [list(o) for o in m.offsets]}
    return event_row(session_id, t_s, "platform.survey", link, detail)


def platform_rows(session_id: int, link: str, t_s: float, m: Message) -> tuple[str, Row]:
    """(table name, row) for any platform-link message."""
    if isinstance(m, Targets):
        return "targets", targets_row(session_id, link, t_s, m)
    if isinstance(m, Status):
        return "statuses", status_row(session_id, link, t_s, m)
    return "events", other_platform_event(session_id, link, t_s, m)


def event_row(
    session_id: int, t_s: float, kind: str, source: str, detail: Mapping[str, Any] | None
) -> Row:
    clean = None if detail is None else json_safe(dict(detail))
    return {"session_id": session_id, "t_s": t_s, "kind": kind, "source": source, "detail": clean}


def json_safe(value: Any) -> Any:
    """Make a value storable as JSON everywhere: NaN and infinities become None (PostgreSQL
    refuses them), bytes become lists of ints, tuples lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, bytes | bytearray):
        return list(value)
    if value is None or isinstance(value, str | int | bool):
        return value
    return str(value)
