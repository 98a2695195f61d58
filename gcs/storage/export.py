"""Exporting a session: platform data as CSV or JSON lines, helicopter traffic as a .tlog.

CSV and JSON lines hold the decoded TARGETS and STATUS rows merged in time order, one per
line, each with its arrival time (epoch seconds) and link. The CSV has one header for both:
the ``msg`` column says which columns are filled. A stored value that is not finite (NaN or
an infinity: PostgreSQL keeps them, SQLite keeps infinities) is ``null`` in JSON lines, which
strict JSON readers need, and an empty field in the CSV. The .tlog is what MAVProxy writes and
pymavlink's ``mavutil`` and MAVExplorer read: each MAVLink message's raw bytes after its
arrival (or sending) time as an 8-byte big-endian count of microseconds since the epoch. It is
rebuilt from the raw chunks of the session's vehicle links, both directions in the order they
were recorded, each direction parsed with its own parser of the generated dialect: it holds
exactly the messages the helicopter sent and the bridge's own (heartbeats, commands,
set-points), signatures and all, as MAVProxy's tlogs hold both directions.
"""

from __future__ import annotations

import csv
import heapq
import json
import math
import struct
from collections.abc import Callable, Iterator
from typing import IO, Any

from sqlalchemy import Connection, Table, select

from gcs.storage.convert import (
    LAT_COLS,
    LON_COLS,
    json_safe,
    status_from_row,
    targets_from_row,
)
from gcs.storage.models import Base
from gcs.storage.sessions import session_links, traffic

TLOG_STAMP = struct.Struct(">Q")
PAGE = 5000
_T_COLS = ["seq", *(c for pair in zip(LAT_COLS, LON_COLS, strict=True) for c in pair)]
TARGETS_COLS = [*_T_COLS, "v_north_m_s", "v_east_m_s", "heading_deg"]
STATUS_COLS = [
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
]
CSV_HEADER = ["t_s", "link", "msg", *TARGETS_COLS, *STATUS_COLS]


def _pages(conn: Connection, table: Table, session_id: int) -> Iterator[dict[str, Any]]:
    last_t, last_id = float("-inf"), -1
    c = table.c
    while True:
        page = (
            conn.execute(
                select(table)
                .where(c.session_id == session_id)
                .where((c.t_s > last_t) | ((c.t_s == last_t) & (c.id > last_id)))
                .order_by(c.t_s, c.id)
                .limit(PAGE)
            )
            .mappings()
            .all()
        )
        if not page:
            return
        yield from (dict(r) for r in page)
        last_t, last_id = page[-1]["t_s"], page[-1]["id"]


def platform_rows(conn: Connection, session_id: int) -> Iterator[tuple[str, dict[str, Any]]]:
    """("TARGETS" | "STATUS", row) for the session, merged in arrival order (at one arrival
    time, TARGETS first: the tables keep no order between each other)."""
    t = Base.metadata.tables
    targets = (("TARGETS", r) for r in _pages(conn, t["targets"], session_id))
    statuses = (("STATUS", r) for r in _pages(conn, t["statuses"], session_id))
    return heapq.merge(targets, statuses, key=lambda item: (item[1]["t_s"], item[0] != "TARGETS"))


def write_csv(
    rows: Iterator[tuple[str, dict[str, Any]]], out: IO[str], tick: Callable[[], None]
) -> int:
    w = csv.writer(out, lineterminator="\n")
    w.writerow(CSV_HEADER)
    n = 0
    for kind, r in rows:
        cols = TARGETS_COLS if kind == "TARGETS" else STATUS_COLS
        fill = {c: r[c] for c in cols}
        if kind == "STATUS":
            fill["seq"] = r["seq"]
        w.writerow([repr(r["t_s"]), r["link"], kind, *(_cell(fill.get(c)) for c in CSV_HEADER[3:])])
        n += 1
        tick()
    return n


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def write_jsonl(
    rows: Iterator[tuple[str, dict[str, Any]]], out: IO[str], tick: Callable[[], None]
) -> int:
    from gcs.commands.decode import message_json  # the same JSON as `deckhand decode`

    n = 0
    for kind, r in rows:
        msg = targets_from_row(r) if kind == "TARGETS" else status_from_row(r)
        obj = json_safe({"t_s": r["t_s"], "link": r["link"], **message_json(msg)})
        out.write(json.dumps(obj, allow_nan=False) + "\n")
        n += 1
        tick()
    return n


def vehicle_link_names(conn: Connection, session_id: int) -> list[str]:
    return [s.name for s in session_links(conn, session_id) if s.role == "vehicle"]


def write_tlog(conn: Connection, session_id: int, out: IO[bytes], tick: Callable[[], None]) -> int:
    """Every MAVLink message of the session's vehicle links, both ways, stamped; the count."""
    from pymavlink.dialects.v20 import ardupilotmega as dialect

    parsers: dict[tuple[str, bool], Any] = {}  # one per link and direction: two byte streams
    n = 0
    links = vehicle_link_names(conn, session_id)
    for link, t_s, outgoing, data in traffic(conn, session_id, links=links):
        parser = parsers.get((link, outgoing))
        if parser is None:
            parser = parsers[link, outgoing] = dialect.MAVLink(None)
            parser.robust_parsing = True
        stamp = TLOG_STAMP.pack(round(t_s * 1e6))
        for msg in parser.parse_buffer(data) or []:
            if msg.get_type() == "BAD_DATA":
                continue
            out.write(stamp + bytes(msg.get_msgbuf()))
            n += 1
        tick()
    return n
