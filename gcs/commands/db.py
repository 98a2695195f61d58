"""``deckhand db upgrade [--db URL]``: bring a database's schema forward to this deckhand's."""

from __future__ import annotations

import argparse

HELP = "database maintenance: `db upgrade` migrates a database to this deckhand's schema"


def add_db_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--db",
        metavar="URL",
        help="SQLAlchemy URL or SQLite file path (default: $DECKHAND_DB or ./deckhand.db)",
    )


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="db_command", metavar="ACTION", required=True)
    up = sub.add_parser("upgrade", help="run the schema migrations up to the newest revision")
    add_db_argument(up)
    cur = sub.add_parser("current", help="print the database's schema revision")
    add_db_argument(cur)


def run(args: argparse.Namespace) -> int:
    from sqlalchemy import exc

    from gcs.commands.common import error
    from gcs.storage import migrate
    from gcs.storage.db import (
        StorageError,
        check_integrity,
        create_engine_for,
        describe_error,
        safe_url,
    )

    try:  # reading the revision creates nothing; an upgrade may start a new database
        engine = create_engine_for(args.db, must_exist=args.db_command == "current")
    except StorageError as e:
        return error("db", str(e))
    try:
        check_integrity(engine)
        if args.db_command == "current":
            with engine.connect() as conn:
                print(migrate.current_revision(conn) or "(empty)")
            return 0
        before, after = migrate.upgrade(engine)
    except StorageError as e:
        return error("db", str(e))
    except exc.SQLAlchemyError as e:
        return error("db", f"cannot upgrade {safe_url(engine)}: {describe_error(e)}")
    finally:
        engine.dispose()
    if before == after:
        print(f"{safe_url(engine)}: already at revision {after}")
    else:
        print(f"{safe_url(engine)}: upgraded from {before or '(empty)'} to {after}")
    return 0
