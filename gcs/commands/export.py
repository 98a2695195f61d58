"""``deckhand export --session N --format csv|jsonl|tlog --out PATH``: a session to a file.

csv and jsonl: the platform's decoded TARGETS and STATUS in time order; tlog: the
helicopter's MAVLink traffic as MAVProxy writes it (``mavutil`` and MAVExplorer read it).
``--out -`` writes to standard output.
"""

from __future__ import annotations

import argparse
import os
import sys

from gcs.commands.db import add_db_argument

HELP = "export a session: platform data as csv or jsonl, helicopter traffic as a MAVLink tlog"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_db_argument(p)
    p.add_argument("--session", type=int, required=True, metavar="N", help="session id")
    p.add_argument("--format", choices=("csv", "jsonl", "tlog"), required=True)
    p.add_argument("--out", required=True, metavar="PATH", help="output file, or - for stdout")


def _export(args: argparse.Namespace, conn: object, out: object) -> int:
    from sqlalchemy import Connection

    from gcs.commands.common import progress
    from gcs.storage import export
    from gcs.storage.sessions import summary

    assert isinstance(conn, Connection)
    counts = summary(conn, args.session).counts
    if args.format == "tlog":
        total = counts["raw_chunks"]
        with progress("exporting tlog", total) as bar:
            return export.write_tlog(conn, args.session, out, lambda: bar.advance(1))  # type: ignore[arg-type]
    total = counts["targets"] + counts["statuses"]
    writer = export.write_csv if args.format == "csv" else export.write_jsonl
    with progress(f"exporting {args.format}", total) as bar:
        rows = export.platform_rows(conn, args.session)
        return writer(rows, out, lambda: bar.advance(1))  # type: ignore[arg-type]


def run(args: argparse.Namespace) -> int:
    from sqlalchemy import exc

    from gcs.commands.common import error
    from gcs.storage.db import StorageError, describe_error, open_database

    try:
        engine = open_database(args.db, read_only=True)
    except StorageError as e:
        return error("export", str(e))
    binary = args.format == "tlog"
    try:
        with engine.connect() as conn:
            from gcs.storage.sessions import summary

            summary(conn, args.session)  # a missing session is an error before any file
            if args.out == "-":
                out = sys.stdout.buffer if binary else sys.stdout
                n = _export(args, conn, out)
            else:
                with open(args.out, "wb" if binary else "w", newline=None if binary else "") as f:
                    n = _export(args, conn, f)
    except StorageError as e:
        return error("export", str(e))
    except exc.SQLAlchemyError as e:
        return error("export", describe_error(e))
    except BrokenPipeError:  # `deckhand export ... --out - | head`: the reader had enough
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:
        return error("export", f"cannot write {args.out}: {e.strerror}")
    finally:
        engine.dispose()
    what = "MAVLink messages" if binary else "platform messages"
    print(f"session {args.session}: {n} {what} to {args.out}", file=sys.stderr)
    return 0
