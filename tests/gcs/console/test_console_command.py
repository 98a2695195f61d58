"""``deckhand console`` on real links: a subprocess on a pseudo-terminal, fed by the two
simulator processes over loopback UDP; the screen is read back from the terminal. The
headless test puts a relay between the console and the simulated helicopter to hear what the
helicopter hears."""

from __future__ import annotations

import fcntl
import json
import os
import re
import select
import signal
import socket
import sqlite3
import struct
import subprocess
import sys
import termios
import threading
import time
from pathlib import Path

import pytest
from daemon_helpers import free_udp_port, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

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


class Relay:
    """UDP between the simulated helicopter (which sends to ``port``) and the console's vehicle
    link, both ways; keeps when each ground-station heartbeat went to the helicopter and
    whether the helicopter's last heartbeat said armed."""

    def __init__(self, console_port: int) -> None:
        self.heli = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.heli.bind(("127.0.0.1", 0))
        self.port = int(self.heli.getsockname()[1])
        self.console = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.console.connect(("127.0.0.1", console_port))
        self.gcs_heartbeats: list[float] = []
        self.heli_armed: list[bool] = []
        self._heli_addr: tuple[str, int] | None = None
        self._down = mavlink.MAVLink(None)  # console -> helicopter
        self._up = mavlink.MAVLink(None)  # helicopter -> console
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop:
            ready, _, _ = select.select([self.heli, self.console], [], [], 0.1)
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65536)
                except OSError:
                    continue  # the console's port is not open yet
                if sock is self.heli:
                    self._heli_addr = addr
                    self._note_up(data)
                    self.console.send(data)
                elif self._heli_addr is not None:
                    self._note_down(data)
                    self.heli.sendto(data, self._heli_addr)

    def _note_down(self, data: bytes) -> None:
        for msg in self._down.parse_buffer(data) or []:
            if msg.get_type() == "HEARTBEAT" and msg.type == mavlink.MAV_TYPE_GCS:
                self.gcs_heartbeats.append(time.monotonic())

    def _note_up(self, data: bytes) -> None:
        for msg in self._up.parse_buffer(data) or []:
            if msg.get_type() == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS:
                self.heli_armed.append(bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED))

    def close(self) -> None:
        self._stop = True
        self._thread.join(5)
        self.heli.close()
        self.console.close()


def test_quit_armed_keep_running_headless_flies_on_until_sigterm_then_holds(tmp_path: Path) -> None:
    db = tmp_path / "headless.sqlite"
    p_port, v_port = free_udp_port(), free_udp_port()
    relay = Relay(v_port)
    term = Terminal(
        [sys.executable, "-m", "gcs.cli", "console", "--platform", f"udp:127.0.0.1:{p_port}",
         "--vehicle", f"udp:127.0.0.1:{v_port}", "--db", f"sqlite:///{db}"]
    )  # fmt: skip
    sims = [
        sim("platform", "--gs", f"udpout:127.0.0.1:{p_port}"),
        # Armed on the ground without the interlock, it would disarm itself after 10 s.
        sim(
            "heli",
            "--mavlink",
            f"udpout:127.0.0.1:{relay.port}",
            "--param",
            "DISARM_DELAY=600",
            "--param",
            "SIM_INTERLOCK_BOOT=0",
        ),
    ]
    try:
        wait_until(lambda: "STABILIZE" in term.text, 40, "the helicopter's mode on screen")
        wait_until(lambda: relay.gcs_heartbeats, 20, "the console's heartbeat at the helicopter")
        deadline = time.monotonic() + 40
        while not (relay.heli_armed and relay.heli_armed[-1]):  # its GPS may need a moment
            assert time.monotonic() < deadline, "the helicopter never armed"
            term.type("A")
            wait_until(lambda: "This moves the helicopter" in term.text, 10, "the question")
            term.type("y")
            time.sleep(1.0)
        term.type("q")
        wait_until(lambda: "Keep running headless" in term.text, 20, "the quit question")
        assert term.proc.poll() is None
        term.type("k")
        wait_until(lambda: "runs on headless" in term.text, 20, "the console closing")
        headless_at = time.monotonic()
        armed_from = len(relay.heli_armed)
        # Longer than the helicopter's GCS failsafe (FS_GCS_TIMEOUT 5 s): still hearing us.
        wait_until(lambda: "status session=" in term.text, 20, "the bridge's status line")
        wait_until(lambda: time.monotonic() - headless_at > 7.0, 10, "7 s headless")
        heard = [t for t in relay.gcs_heartbeats if t > headless_at]
        armed_since = relay.heli_armed[armed_from:]
        assert term.proc.poll() is None
        os.killpg(term.proc.pid, signal.SIGTERM)
        assert term.proc.wait(30) == 0
        wait_until(lambda: "reports BRAKE" in term.text, 5, "the hand-over line")
    finally:
        for p in sims:
            p.terminate()
            p.wait(10)
        term.close()
        relay.close()
    assert len(heard) >= 3  # the pilot's 1 Hz heartbeat went on after the console closed
    assert armed_since and all(armed_since)  # and the helicopter never lost its ground station
    assert "deckhand console: hold: the helicopter reports BRAKE" in term.text
    with sqlite3.connect(db) as conn:
        rows = conn.execute("select detail from events where kind = 'mission.alarm'").fetchall()
    safe = [json.loads(d) for (d,) in rows if json.loads(d)["name"] == "safe state"]
    assert [d["detail"] for d in safe] == ["hold: console stopped by a signal"]  # recorded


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
