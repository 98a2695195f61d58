"""Exit statuses as an operator meets them: 2 for a command line that cannot run, 1 for a
failure, nothing created by a command that fails or only reads, a closed pipe ends quietly.

Real ``deckhand`` subprocesses in a folder of their own, real SQLite files.
"""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

import pytest
from cli_helpers import DECKHAND, deckhand, environ, one_error_line, table_count

from bridge.clock import run
from bridge.station.link_spec import LinkSpec
from gcs.recorder import Recorder
from gcs.storage.db import open_database
from gcs.storage.sessions import create_session

pytestmark = pytest.mark.timeout(120)
T0 = 1.8e9


def recorded(db: Path, seconds: int = 10) -> Path:
    """A session of one platform link with a chunk a second for ``seconds`` seconds."""
    engine = open_database(str(db))

    async def go() -> None:
        links = [LinkSpec("platform", "udp::1", "platform")]
        async with Recorder(engine, links, epoch=lambda: T0) as rec:
            for k in range(seconds + 1):
                rec.raw("platform", T0 + k, bytes([k]) * 8)

    run(go(), speedup=None)
    engine.dispose()
    return db


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (("--out", "nope://x"), "nope://x"),
        (("--speed", "-1", "--out", "udpout:127.0.0.1:9"), "--speed"),
        (("--from", "-3", "--out", "udpout:127.0.0.1:9"), "--from"),
    ],
)
def test_replay_misuse_is_exit_2(tmp_path: Path, args: tuple[str, ...], named: str) -> None:
    db = recorded(tmp_path / "r.sqlite")
    done = deckhand("replay", "--db", str(db), "--session", "1", *args, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert named in one_error_line(done, "replay")


def test_replay_from_past_the_end_says_so_and_fails(tmp_path: Path) -> None:
    db = recorded(tmp_path / "r.sqlite")
    out = ("--out", "udpout:127.0.0.1:9")
    done = deckhand("replay", "--db", str(db), "--session", "1", "--from", "99999", *out,
                    cwd=tmp_path)  # fmt: skip
    assert done.returncode == 1, done.stderr
    line = one_error_line(done, "replay")
    assert "--from 99999 is past the end of session 1" in line and "10.0 s" in line


def test_import_of_random_bytes_makes_no_session_and_fails(tmp_path: Path) -> None:
    capture = tmp_path / "random.bin"
    capture.write_bytes(os.urandom(4096))
    db = tmp_path / "kept.sqlite"
    open_database(str(db)).dispose()
    done = deckhand("import", str(capture), "--db", str(db), cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert "no platform-link message in 4096 bytes" in one_error_line(done, "import")
    assert table_count(db, "sessions") == 0 and table_count(db, "raw_chunks") == 0
    fresh = deckhand("import", str(capture), cwd=tmp_path)  # the default database
    assert fresh.returncode == 1 and not (tmp_path / "deckhand.db").exists()


def test_import_byte_rate_zero_is_exit_2(tmp_path: Path) -> None:
    capture = tmp_path / "c.bin"
    capture.write_bytes(bytes(64))
    done = deckhand("import", str(capture), "--byte-rate", "0", cwd=tmp_path)
    assert done.returncode == 2 and "--byte-rate" in done.stderr
    assert list(tmp_path.iterdir()) == [capture]


def test_db_current_creates_no_database(tmp_path: Path) -> None:
    done = deckhand("db", "current", cwd=tmp_path)
    assert done.returncode == 1
    assert "no database at" in one_error_line(done, "db")
    assert list(tmp_path.iterdir()) == []


def test_a_log_whose_link_fails_to_open_creates_no_database(tmp_path: Path) -> None:
    done = deckhand("log", "--platform", str(tmp_path / "no-such-tty"), cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert "cannot open" in done.stderr and "Traceback" not in done.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_failing_log_keeps_a_database_that_was_there(tmp_path: Path) -> None:
    db = recorded(tmp_path / "deckhand.db")
    done = deckhand("log", "--platform", str(tmp_path / "no-such-tty"), cwd=tmp_path)
    assert done.returncode == 1 and table_count(db, "sessions") == 1


def many_sessions(db: Path, n: int) -> None:
    engine = open_database(str(db))
    with engine.begin() as conn:
        for k in range(n):
            create_session(conn, T0 + k, [LinkSpec("p", "udp::1", "platform")], source="log")
    engine.dispose()


def test_sessions_into_a_closed_pipe_ends_quietly(tmp_path: Path) -> None:
    """More than a pipe holds (64 KiB), so the write after ``head`` has gone must fail."""
    db = tmp_path / "many.sqlite"
    many_sessions(db, 800)
    lister = subprocess.Popen(
        [DECKHAND, "sessions", "--db", str(db)],
        cwd=tmp_path,
        env=environ(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert lister.stdout is not None and lister.stderr is not None
    head = subprocess.run(["head", "-1"], stdin=lister.stdout, capture_output=True, timeout=60)
    lister.stdout.close()
    err = lister.stderr.read().decode()
    lister.wait(60)
    assert head.stdout.decode().split()[:2] == ["id", "start"]
    assert err == ""
    assert lister.returncode == -signal.SIGPIPE  # as `yes | head -1` ends: killed by SIGPIPE
