"""One database for every command: ``--db``, else a ``--config`` file's URL, else
``$DECKHAND_DB`` (a URL or a path), else ``./deckhand.db``. Real subprocesses, real files."""

from __future__ import annotations

import signal
import socket
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
from cli_helpers import DECKHAND, deckhand, environ, table_count

pytestmark = pytest.mark.timeout(120)


def test_config_show_names_the_database_deckhand_db_gives(tmp_path: Path) -> None:
    db = tmp_path / "ops.sqlite"
    shown = deckhand("config", "show", cwd=tmp_path, db_env=str(db))
    assert shown.returncode == 0, shown.stderr
    assert f'url = "sqlite:///{db}"' in shown.stdout
    plain = deckhand("config", "show", cwd=tmp_path)
    assert 'url = "sqlite:///deckhand.db"' in plain.stdout


def await_session(db: Path, proc: subprocess.Popen[str], wrong: Path) -> None:
    """Until ``db`` holds the session (an AssertionError if ``wrong`` appears instead)."""
    while proc.poll() is None:
        assert not wrong.exists(), f"recorded into {wrong}"
        try:
            if db.exists() and table_count(db, "sessions") == 1:
                return
        except sqlite3.OperationalError:
            pass  # the migrations are still making the tables
        time.sleep(0.05)
    raise AssertionError(f"deckhand log ended first: {proc.returncode}")


def test_a_config_file_without_a_database_records_where_deckhand_db_says(tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    config = tmp_path / "station.toml"
    config.write_text(f'[[links]]\nname = "platform"\nrole = "platform"\n'
                      f'url = "udp:127.0.0.1:{port}"\n')  # fmt: skip
    db = tmp_path / "elsewhere.sqlite"
    log = subprocess.Popen([DECKHAND, "log", "--config", str(config)], cwd=tmp_path,
                           env=environ(str(db)), stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        await_session(db, log, tmp_path / "deckhand.db")
    finally:
        log.send_signal(signal.SIGTERM)
    _, err = log.communicate(timeout=60)
    assert log.returncode == 0, err
    assert not (tmp_path / "deckhand.db").exists()
    current = deckhand("db", "current", cwd=tmp_path, db_env=f"sqlite:///{db}")  # a URL too
    assert current.returncode == 0 and current.stdout.strip() not in ("", "(empty)")
