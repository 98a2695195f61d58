"""``deckhand sessions [--db URL]``: the recorded sessions with duration, links and counts."""

from __future__ import annotations

import argparse
import datetime as dt
import json

from gcs.commands.db import add_db_argument

HELP = "list recorded sessions: start, duration, links, message counts"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_db_argument(p)
    p.add_argument("--json", action="store_true", help="one JSON object per session")


def _when(t_s: float) -> str:
    return dt.datetime.fromtimestamp(t_s, dt.UTC).strftime("%Y-%m-%d %H:%M:%S")


def run(args: argparse.Namespace) -> int:
    from sqlalchemy import exc

    from gcs.commands.common import error
    from gcs.storage.db import StorageError, describe_error, open_database
    from gcs.storage.sessions import list_sessions

    try:
        engine = open_database(args.db, read_only=True)
        with engine.connect() as conn:
            sessions = list_sessions(conn)
        engine.dispose()
    except StorageError as e:
        return error("sessions", str(e))
    except exc.SQLAlchemyError as e:
        return error("sessions", describe_error(e))
    if args.json:
        for s in sessions:
            print(json.dumps(_as_json(s)))
        return 0
    print(f"{'id':>4}  {'start (UTC)':19}  {'duration':>9}  {'source':7}  counts / links")
    for s in sessions:
        counts = " ".join(f"{k}={v}" for k, v in s.counts.items())
        links = ", ".join(f"{ln.name}={ln.url}" for ln in s.links) or "-"
        open_mark = "" if s.ended_at_s is not None else " (not closed)"
        print(
            f"{s.id:>4}  {_when(s.started_at_s)}  {s.duration_s:>8.1f}s  {s.source:7}  "
            f"{counts}{open_mark}\n{'':>45}host: {s.host or '-'}  links: {links}"
        )
    return 0


def _as_json(s: object) -> dict[str, object]:
    from gcs.storage.sessions import SessionSummary

    assert isinstance(s, SessionSummary)
    return {
        "id": s.id,
        "started_at_s": s.started_at_s,
        "ended_at_s": s.ended_at_s,
        "duration_s": s.duration_s,
        "source": s.source,
        "software_version": s.software_version,
        "host": s.host,
        "links": [{"name": ln.name, "role": ln.role, "url": ln.url} for ln in s.links],
        "counts": s.counts,
    }
