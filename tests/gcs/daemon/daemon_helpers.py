"""Real parts for the daemon tests: the daemon as a subprocess, senders, a removable pty."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
import tty
from collections.abc import Callable
from pathlib import Path

import gcs_test_data as data

from protocol import encode


def wait_until(cond: Callable[[], object], timeout_s: float, what: str) -> None:
    """Poll ``cond`` until it is true; fail naming ``what`` after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Daemon:
    """``deckhand log`` in a subprocess, its stderr (the log) in a file."""

    def __init__(self, tmp: Path, args: list[str]) -> None:
        self.log_path = tmp / f"daemon-{time.monotonic_ns()}.log"
        self._log = self.log_path.open("wb")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "gcs.cli", "log", *args],
            stdout=subprocess.DEVNULL,
            stderr=self._log,
        )

    def text(self) -> str:
        return self.log_path.read_text(errors="replace")

    def wait_log(self, pattern: str, timeout_s: float = 20.0, after: int = 0) -> re.Match[str]:
        found: list[re.Match[str]] = []

        def seen() -> bool:
            m = re.compile(pattern).search(self.text(), after)
            if m:
                found.append(m)
            if self.proc.poll() is not None and not m:
                raise AssertionError(f"daemon exited {self.proc.returncode}: {self.text()}")
            return m is not None

        wait_until(seen, timeout_s, f"{pattern!r} in the daemon's log")
        return found[0]

    def stop(self, sig: int = signal.SIGTERM, timeout_s: float = 20.0) -> int:
        self.proc.send_signal(sig)
        rc = self.proc.wait(timeout_s)
        self._log.close()
        return rc

    def __enter__(self) -> Daemon:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self._log.close()


class Pty:
    """A pseudo-terminal whose slave is reached through a path that can vanish and return."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.master = -1
        self.slave = -1
        self.create()

    def create(self) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()
        self.path.symlink_to(os.ttyname(self.slave))

    def remove(self) -> None:
        self.path.unlink()
        os.close(self.master)
        os.close(self.slave)
        self.master = self.slave = -1

    def write(self, data: bytes) -> bool:
        if self.master < 0:
            return False
        try:
            return os.write(self.master, data) == len(data)
        except OSError:  # full (no reader yet) or gone
            return False

    def read_all(self) -> bytes:
        out = b""
        with contextlib.suppress(OSError):
            while chunk := os.read(self.master, 4096):
                out += chunk
        return out


class Senders:
    """A platform at 20 Hz over UDP (and a pty), a helicopter at 50 Hz over UDP, in a thread.

    ``sent`` counts what each stream got out; ``paused`` stops everything while set.
    """

    def __init__(
        self, platform_port: int | None, heli_port: int | None, pty: Pty | None = None
    ) -> None:
        self.platform_port, self.heli_port, self.pty = platform_port, heli_port, pty
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.sent = {"platform": 0, "serial": 0, "heli": 0}
        self.paused = threading.Event()
        self.limit: int | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._mav = data.mav()

    def start(self, limit: int | None = None) -> Senders:
        self.limit = limit
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.udp.close()

    def _due(self, key: str) -> bool:
        return self.limit is None or self.sent[key] < self.limit

    def _tick(self, k: int) -> None:
        if k % 5 == 0:
            n = self.sent["platform"]
            frame = encode(data.targets(n), n % 256)
            if self.platform_port and self._due("platform"):
                self.udp.sendto(frame, ("127.0.0.1", self.platform_port))
                self.sent["platform"] += 1
            if self.pty is not None and self._due("serial"):
                m = self.sent["serial"]
                if self.pty.write(encode(data.targets(m), m % 256)):
                    self.sent["serial"] += 1
        if k % 2 == 0 and self.heli_port and self._due("heli"):
            self.udp.sendto(
                data.mav_bytes(self._mav, self.sent["heli"]), ("127.0.0.1", self.heli_port)
            )
            self.sent["heli"] += 1

    def _run(self) -> None:
        k = 0
        next_t = time.monotonic()
        while not self._stop.is_set():
            if not self.paused.is_set():
                self._tick(k)
                k += 1
            next_t += 0.01
            delay = next_t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_t = time.monotonic()

    def received_anything(self) -> bool:
        """Did anyone send to the senders' socket? (the daemon must never transmit)"""
        self.udp.setblocking(False)
        try:
            return bool(self.udp.recv(65536))
        except BlockingIOError:
            return False


def query(db: Path, sql: str, *params: object) -> list[tuple[object, ...]]:
    """A read on the daemon's database through a separate connection (WAL: no blocking)."""
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=10)
    try:
        return conn.execute(sql, params).fetchall()
    finally:
        conn.close()


def count(db: Path, table: str, where: str = "1=1", *params: object) -> int:
    if not db.exists():
        return 0
    try:
        return int(query(db, f"SELECT count(*) FROM {table} WHERE {where}", *params)[0][0])
    except sqlite3.OperationalError:  # not created yet
        return 0
