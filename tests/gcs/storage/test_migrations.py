"""Migrations: new databases are made by them, old ones brought forward, newer ones refused."""

from __future__ import annotations

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import text

from gcs.cli import main
from gcs.storage import migrate
from gcs.storage.db import StorageError, create_engine_for, open_database
from gcs.storage.models import Base


def test_a_new_database_is_stamped_and_matches_the_models(db_url: str) -> None:
    engine = open_database(db_url)
    with engine.connect() as conn:
        assert migrate.current_revision(conn) == migrate.head_revision()
        ctx = MigrationContext.configure(conn, opts={"compare_type": True})
        assert compare_metadata(ctx, Base.metadata) == []
    engine.dispose()


def _make_at_first_revision(db_url: str) -> None:
    engine = create_engine_for(db_url)
    with engine.begin() as conn:
        command.upgrade(migrate.alembic_config(conn), "0001")
        conn.execute(
            text(
                "INSERT INTO sessions (started_at_s, source, software_version) "
                "VALUES (1.7e9, 'log', '0.0.1')"
            )
        )
    engine.dispose()


def test_an_old_database_is_refused_until_upgraded_then_keeps_its_rows(
    db_url: str, capsys: pytest.CaptureFixture[str]
) -> None:
    _make_at_first_revision(db_url)
    with pytest.raises(StorageError, match=r"older than this deckhand.*deckhand db upgrade"):
        open_database(db_url)
    assert main(["sessions", "--db", db_url]) == 1
    assert "deckhand db upgrade" in capsys.readouterr().err
    assert main(["db", "upgrade", "--db", db_url]) == 0
    assert "upgraded from 0001 to 0002" in capsys.readouterr().out
    engine = open_database(db_url)
    with engine.connect() as conn:
        assert conn.execute(text("SELECT count(*) FROM sessions")).scalar_one() == 1
        assert conn.execute(text("SELECT count(*) FROM vehicle_messages")).scalar_one() == 0
        ctx = MigrationContext.configure(conn, opts={"compare_type": True})
        assert compare_metadata(ctx, Base.metadata) == []
    engine.dispose()
    assert main(["db", "upgrade", "--db", db_url]) == 0
    assert "already at revision 0002" in capsys.readouterr().out


def test_migrations_go_down_and_up_again(db_url: str) -> None:
    engine = open_database(db_url)
    with engine.begin() as conn:
        command.downgrade(migrate.alembic_config(conn), "base")
    with engine.connect() as conn:
        assert migrate.current_revision(conn) is None
    migrate.upgrade(engine)
    engine.dispose()


@pytest.mark.parametrize(
    "argv",
    [
        ["sessions"],
        ["db", "upgrade"],
        ["export", "--session", "1", "--format", "csv", "--out", "OUT"],
        ["replay", "--session", "1", "--out", "udpout:127.0.0.1:9"],
        ["import", "CAPTURE"],
    ],
)
def test_a_database_from_a_newer_deckhand_is_refused_by_every_command(
    db_url: str, argv: list[str], capsys: pytest.CaptureFixture[str], tmp_path: object
) -> None:
    engine = open_database(db_url)
    with engine.begin() as conn:
        conn.execute(text("UPDATE alembic_version SET version_num = '9999_future'"))
    engine.dispose()
    capture = f"{tmp_path}/capture.bin"
    with open(capture, "wb") as f:
        f.write(b"\xeb\x90")
    argv = [a.replace("OUT", f"{tmp_path}/out.csv").replace("CAPTURE", capture) for a in argv]
    assert main([*argv, "--db", db_url]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "9999_future" in err and "newer deckhand" in err
