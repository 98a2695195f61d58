"""``deckhand import CAPTURE --db URL``: a raw platform-link capture into a new session."""

from __future__ import annotations

import argparse
import os

from gcs.commands.db import add_db_argument

HELP = "import a raw platform-link capture file into a new recording session"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("capture", metavar="CAPTURE", help="file of raw platform-link bytes")
    add_db_argument(p)
    p.add_argument(
        "--link", default="platform", metavar="NAME", help="link name the rows get (platform)"
    )
    p.add_argument(
        "--byte-rate",
        type=float,
        default=None,
        metavar="B_PER_S",
        help="the rate the bytes are taken to have arrived at (default 1140, TARGETS at 20 Hz)",
    )


def run(args: argparse.Namespace) -> int:
    from gcs.cli import UsageError
    from gcs.commands.common import created_only_on_success

    if args.byte_rate is not None and not args.byte_rate > 0:
        raise UsageError(f"--byte-rate must be positive, got {args.byte_rate:g}")
    return created_only_on_success(args.db, lambda: _import(args))


def _import(args: argparse.Namespace) -> int:
    from sqlalchemy import exc

    from gcs.commands.common import error, progress
    from gcs.storage.db import StorageError, describe_error, open_database
    from gcs.storage.ingest import NOMINAL_BYTE_RATE, EmptyCapture, import_capture

    rate = NOMINAL_BYTE_RATE if args.byte_rate is None else args.byte_rate
    try:
        with open(args.capture, "rb") as f:
            data = f.read()
        started = os.stat(args.capture).st_mtime - len(data) / rate
    except OSError as e:
        return error("import", f"cannot read {args.capture}: {e.strerror}")
    try:
        engine = open_database(args.db)
    except StorageError as e:
        return error("import", str(e))
    try:
        with progress(f"importing {args.capture}", None) as bar:
            result = import_capture(
                engine,
                data,
                source_name=os.path.abspath(args.capture),
                started_at_s=started,
                byte_rate=rate,
                link=args.link,
                progress=bar.advance,
            )
    except EmptyCapture as e:
        return error("import", f"{args.capture}: {e}")
    except exc.SQLAlchemyError as e:
        return error("import", f"nothing imported: {describe_error(e)}")
    finally:
        engine.dispose()
    s = result.stats
    print(
        f"session {result.session_id}: {s.total_messages} messages "
        f"({', '.join(f'{k} {v}' for k, v in s.messages.items())}); "
        f"crc_errors {s.crc_errors}, bad_headers {s.bad_headers}, truncated {s.truncated}, "
        f"bytes_discarded {s.bytes_discarded}, seq_gaps {s.seq_gaps}, "
        f"invalid_values {s.invalid_values}; "
        f"{result.rows['raw_chunks']} raw chunks over {result.duration_s:.1f} s"
    )
    return 0
