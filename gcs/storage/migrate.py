"""Schema migrations with Alembic, run from code: no alembic.ini on disk.

The scripts ship inside the package (``gcs/storage/migrations``). A new database is made by
running them, so it is always stamped; ``upgrade`` brings an old one forward; a database whose
revision this deckhand does not know (it came from a newer deckhand) is refused.
"""

from __future__ import annotations

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Connection, Engine, inspect

from gcs.storage.db import StorageError, safe_url

SCRIPT_LOCATION = "gcs.storage:migrations"


def alembic_config(connection: Connection | None = None) -> Config:
    cfg = Config()
    cfg.set_main_option("script_location", SCRIPT_LOCATION)
    cfg.attributes["connection"] = connection
    return cfg


def script_directory() -> ScriptDirectory:
    return ScriptDirectory.from_config(alembic_config())


def head_revision() -> str:
    head = script_directory().get_current_head()
    assert head is not None, "the package ships no migrations"
    return head


def known_revisions() -> set[str]:
    return {s.revision for s in script_directory().walk_revisions()}


def current_revision(conn: Connection) -> str | None:
    return MigrationContext.configure(conn).get_current_revision()


def upgrade(engine: Engine, revision: str = "head") -> tuple[str | None, str]:
    """Run the migrations up to ``revision``; returns (revision before, revision after)."""
    with engine.begin() as conn:
        before = current_revision(conn)
        _refuse_unknown(engine, before)
        command.upgrade(alembic_config(conn), revision)
        after = current_revision(conn)
    assert after is not None
    return before, after


def _refuse_unknown(engine: Engine, revision: str | None) -> None:
    if revision is not None and revision not in known_revisions():
        raise StorageError(
            f"database {safe_url(engine)} has schema revision {revision}, which this deckhand "
            f"does not know (newest known: {head_revision()}): it was written by a newer "
            "deckhand; use that version"
        )


def ensure_current(engine: Engine, *, create: bool = True) -> None:
    """Create an empty database, or check an existing one is at this deckhand's revision."""
    with engine.connect() as conn:
        revision = current_revision(conn)
        has_tables = revision is None and inspect(conn).has_table("sessions")
    _refuse_unknown(engine, revision)
    if revision is None:
        if has_tables:
            raise StorageError(
                f"database {safe_url(engine)} has deckhand tables but no schema revision "
                "(alembic_version); it was not made by deckhand"
            )
        if not create:
            raise StorageError(f"database {safe_url(engine)} holds no deckhand recordings")
        upgrade(engine)
        return
    head = head_revision()
    if revision != head:
        raise StorageError(
            f"database {safe_url(engine)} has schema revision {revision}, older than this "
            f"deckhand's {head}: run `deckhand db upgrade --db {safe_url(engine)}` first"
        )
