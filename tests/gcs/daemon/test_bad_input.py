"""Bad input to the daemon and the storage commands: one line on stderr, non-zero, no traceback."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from daemon_helpers import free_udp_port

from gcs.storage.db import open_database


def deckhand(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def check_all(cases: dict[str, tuple[subprocess.Popen[str], int, str]]) -> None:
    """Every case: the exit status, exactly one stderr line, the words expected, no traceback."""
    for name, (proc, status, words) in cases.items():
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == status, f"{name}: exit {proc.returncode}: {err}"
        assert "Traceback" not in err, f"{name}: {err}"
        lines = err.strip().splitlines()
        assert len(lines) == 1, f"{name}: {err}"
        assert lines[0].startswith("deckhand "), f"{name}: {err}"
        assert words.lower() in lines[0].lower(), f"{name}: {lines[0]!r} lacks {words!r}"


@pytest.fixture
def read_only_db(tmp_path: Path) -> Iterator[str]:
    """A database nobody may write: immutable for root (chattr), mode 0444 for anyone else."""
    path = tmp_path / "ro.sqlite"
    open_database(str(path)).dispose()
    url = str(path)
    if os.geteuid() != 0:
        path.chmod(0o444)
        tmp_path.chmod(0o555)
    elif shutil.which("chattr") and subprocess.run(["chattr", "+i", str(path)]).returncode == 0:
        pass
    else:  # root on a file system without attributes: open it read-only instead
        url = f"sqlite:///file:{path}?mode=ro&uri=true"
    yield url
    if os.geteuid() != 0:
        tmp_path.chmod(0o755)
    else:
        subprocess.run(["chattr", "-i", str(path)], stderr=subprocess.DEVNULL)


def test_each_bad_input_is_one_line_and_a_failure(tmp_path: Path, read_only_db: str) -> None:
    missing = str(tmp_path / "no" / "such" / "dir" / "x.sqlite")
    capture = tmp_path / "capture.bin"
    import gcs_test_data as data

    from protocol import encode

    # One good TARGETS frame: a capture with no message at all is refused before the database.
    capture.write_bytes(encode(data.targets(0), 0))
    good = str(tmp_path / "good.sqlite")
    open_database(good).dispose()
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind(("127.0.0.1", 0))
    busy_port = busy.getsockname()[1]
    port = free_udp_port()
    plat = ["--platform", f"udp:127.0.0.1:{port}"]
    cases = {
        "log, missing directory": (deckhand("log", *plat, "--db", missing), 1, "does not exist"),
        "sessions, missing directory": (deckhand("sessions", "--db", missing), 1, "not exist"),
        "import, missing directory": (
            deckhand("import", str(capture), "--db", missing),
            1,
            "exist",
        ),
        "db upgrade, missing directory": (deckhand("db", "upgrade", "--db", missing), 1, "exist"),
        "log, read-only": (deckhand("log", *plat, "--db", read_only_db), 1, "readonly"),
        "import, read-only": (
            deckhand("import", str(capture), "--db", read_only_db),
            1,
            "readonly",
        ),
        "log, wrong db URL": (deckhand("log", *plat, "--db", "nosuchdb://x/y"), 1, "unknown kind"),
        "sessions, unparsable URL": (
            deckhand("sessions", "--db", "postgresql+psycopg://u@h:notaport/db"),
            1,
            "not a database URL",
        ),
        "export, no server": (
            deckhand(
                "export",
                "--db",
                "postgresql+psycopg://u:p@127.0.0.1:1/db",
                "--session",
                "1",
                "--format",
                "csv",
                "--out",
                str(tmp_path / "o.csv"),
            ),
            1,
            "refused",
        ),
        "log, wrong link URL": (
            deckhand("log", "--platform", "bogus:1", "--db", good),
            2,
            "accepted",
        ),
        "log, port in use": (
            deckhand("log", "--platform", f"udp:127.0.0.1:{busy_port}", "--db", good),
            1,
            "in use",
        ),
        "log, nothing to record": (deckhand("log", "--db", good), 2, "nothing to record"),
        "replay, no such session": (
            deckhand("replay", "--db", good, "--session", "1", "--out", "udpout:127.0.0.1:9"),
            1,
            "no session",
        ),
        "replay, wrong output": (
            deckhand("replay", "--db", good, "--session", "1", "--out", "bogus"),
            2,
            "accepted",
        ),
        "export, no such session": (
            deckhand("export", "--db", good, "--session", "7", "--format", "tlog", "--out", "-"),
            1,
            "no session 7",
        ),
        "import, no capture": (deckhand("import", str(tmp_path / "nope"), "--db", good), 1, "read"),
    }
    try:
        check_all(cases)
    finally:
        busy.close()


def record_one(db: str) -> None:
    """A small session with a platform link, made by the recorder itself."""
    import gcs_test_data as data

    from bridge.clock import run
    from bridge.station.link_spec import LinkSpec
    from gcs.recorder import Recorder
    from protocol import encode

    engine = open_database(db)

    async def go() -> None:
        async with Recorder(engine, [LinkSpec("p0", "udp::1", "platform")]) as rec:
            for k in range(10):
                rec.raw("p0", 1.8e9 + k, encode(data.targets(k), k))

    run(go(), speedup=None)
    engine.dispose()


def test_export_and_replay_refuse_bad_outputs(tmp_path: Path) -> None:
    db = str(tmp_path / "one.sqlite")
    record_one(db)
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind(("127.0.0.1", 0))
    busy_port = busy.getsockname()[1]
    cases = {
        "export, unwritable output": (
            deckhand(
                "export",
                "--db",
                db,
                "--session",
                "1",
                "--format",
                "csv",
                "--out",
                str(tmp_path / "no" / "o.csv"),
            ),
            1,
            "cannot write",
        ),
        "replay, bad output URL": (  # a usage error, found before the database is read
            deckhand("replay", "--db", db, "--session", "1", "--out", "bogus:1"),
            2,
            "accepted",
        ),
        "replay, unknown link": (
            deckhand("replay", "--db", db, "--session", "1", "--out", "x=udpout:127.0.0.1:9"),
            1,
            "no link 'x'",
        ),
        "replay, output port in use": (
            deckhand("replay", "--db", db, "--session", "1", "--out", f"udp:127.0.0.1:{busy_port}"),
            1,
            "in use",
        ),
    }
    try:
        check_all(cases)
    finally:
        busy.close()
