"""Quitting the demo's console with ctrl+q is the operator's choice, not a failure: exit 0.

``deckhand demo`` runs in a real pseudo-terminal (its console needs one); the test waits for
the console's screen, presses ctrl+q, answers the quit question with hold if the helicopter
is already flying, and reads the one line the demo prints after the console has gone (the
JSON report goes to ``--report`` and the session, not over the screen).
"""

from __future__ import annotations

import fcntl
import json
import os
import pty
import select
import struct
import subprocess
import termios
from pathlib import Path

import pytest
from cli_helpers import DECKHAND, environ

pytestmark = pytest.mark.timeout(180)


class Terminal:
    """The master side of a pseudo-terminal of 120x40, and everything read from it."""

    def __init__(self) -> None:
        self.master, self.slave = pty.openpty()
        fcntl.ioctl(self.slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
        self.seen = b""

    def read_until(self, marks: tuple[bytes, ...], proc: subprocess.Popen[bytes]) -> bytes:
        """Read until one of ``marks`` has appeared or the process has ended; which one."""
        while True:
            for mark in marks:
                if mark in self.seen:
                    return mark
            ready, _, _ = select.select([self.master], [], [], 0.2)
            if ready:
                try:
                    self.seen += os.read(self.master, 65536)
                except OSError:  # the slave side closed: the process has gone
                    return b""
            elif proc.poll() is not None:
                return b""


def test_ctrl_q_quits_the_demo_console_with_status_0(tmp_path: Path) -> None:
    term = Terminal()
    env = {**environ(), "TERM": "xterm-256color"}
    report = tmp_path / "report.json"
    demo = subprocess.Popen([DECKHAND, "demo", "--report", str(report)], cwd=tmp_path, env=env,
                            stdin=term.slave, stdout=term.slave, stderr=term.slave)  # fmt: skip
    os.close(term.slave)
    try:
        assert term.read_until((b"REC",), demo) == b"REC", term.seen[-2000:]
        os.write(term.master, b"\x11")  # ctrl+q
        if term.read_until((b"Quit?", b"ended: "), demo) == b"Quit?":
            os.write(term.master, b"h")  # hold: the autopilot keeps it, the console quits
        term.read_until((b"ended: console",), demo)
        assert demo.wait(60) == 0, term.seen[-3000:]
    finally:
        if demo.poll() is None:
            demo.kill()
            demo.wait()
        os.close(term.master)
    assert b"ended: console; the report is in " in term.seen
    assert b'"ended"' not in term.seen  # no JSON over the screen
    assert json.loads(report.read_text())["ended"] == "console"
