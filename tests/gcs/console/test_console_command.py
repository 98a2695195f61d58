"""``deckhand console`` on real links: a subprocess on a pseudo-terminal, fed by the two
simulator processes over loopback UDP; the screen is read back from the terminal."""

from __future__ import annotations

import fcntl
import os
import re
import sqlite3
import struct
import subprocess
import sys
import termios
import threading
from pathlib import Path

import pytest
from daemon_helpers import free_udp_port, wait_until

pytestmark = pytest.mark.timeout(90)
ANSI = re.compile(rb"\x1b\[[0-9;?<>=]*[ -/]*[@-~]|\x1b[()][0-9A-Za-z]|\x1b[=>NOPM78]")


class Terminal:
    """A process on the slave side of a pty; everything it draws is kept, escapes removed."""

    def __init__(self, args: list[str], cols: int = 100, rows: int = 30) -> None:
        self.master, slave = os.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
        env = {**os.environ, "TERM": "xterm-256color", "COLUMNS": str(cols), "LINES": str(rows)}
        self.proc = subprocess.Popen(
            args, stdin=slave, stdout=slave, stderr=slave, env=env, start_new_session=True
        )
        os.close(slave)
        self.raw = b""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while True:
            try:
                chunk = os.read(self.master, 65536)
            except OSError:
                return
            if not chunk:
                return
            self.raw += chunk

    @property
    def text(self) -> str:
        return ANSI.sub(b"", self.raw).decode("utf-8", "replace")

    def type(self, keys: str) -> None:
        os.write(self.master, keys.encode())

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)
        os.close(self.master)


def rows(db: Path, table: str) -> int:
    """Rows in ``table`` so far (0 while the database is not there yet)."""
    try:
        with sqlite3.connect(db) as conn:
            return int(conn.execute(f"select count(*) from {table}").fetchone()[0])
    except sqlite3.Error:
        return 0


def sim(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", "sim", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def test_console_on_the_simulators_shows_both_links_records_and_quits(tmp_path: Path) -> None:
    db = tmp_path / "console.sqlite"
    p_port, v_port = free_udp_port(), free_udp_port()
    term = Terminal(
        [sys.executable, "-m", "gcs.cli", "console", "--platform", f"udp:127.0.0.1:{p_port}",
         "--vehicle", f"udp:127.0.0.1:{v_port}", "--db", f"sqlite:///{db}"]
    )  # fmt: skip
    sims = [
        sim("platform", "--gs", f"udpout:127.0.0.1:{p_port}"),
        sim("heli", "--mavlink", f"udpout:127.0.0.1:{v_port}"),
    ]
    try:
        wait_until(lambda: "RTK fixed" in term.text, 40, "the platform's RTK fix on screen")
        wait_until(lambda: "STABILIZE" in term.text or "GUIDED" in term.text, 30, "heli mode")
        panels = ("REC", "Platform", "Helicopter", "Mission")
        wait_until(lambda: all(w in term.text for w in panels), 20, "the panels")
        wait_until(lambda: rows(db, "targets") > 20, 30, "TARGETS recorded")
        term.type("q")
        assert term.proc.wait(30) == 0
    finally:
        for p in sims:
            p.terminate()
            p.wait(10)
        term.close()
    with sqlite3.connect(db) as conn:
        (source,) = conn.execute("select source from sessions").fetchone()
        (targets,) = conn.execute("select count(*) from targets").fetchone()
    assert source == "console" and targets > 20


def test_console_without_a_terminal_says_so_in_one_line(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "console", "--platform", "udp:127.0.0.1:0",
         "--vehicle", "udp:127.0.0.1:0", "--db", f"sqlite:///{tmp_path / 'x.sqlite'}"],
        capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=60,
    )  # fmt: skip
    assert out.returncode == 1
    assert out.stderr.strip().splitlines() == [
        "deckhand console: error: needs a terminal (use deckhand bridge to run without one)"
    ]


def test_console_needs_both_links() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "console", "--platform", "udp:127.0.0.1:0"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode == 2
    assert "needs both links" in out.stderr and len(out.stderr.strip().splitlines()) == 1
