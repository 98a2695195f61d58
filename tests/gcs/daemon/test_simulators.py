"""The daemon recording the simulators themselves: ``deckhand sim platform`` over UDP and over
a serial line (a pseudo-terminal), ``deckhand sim heli`` over UDP; then the session exported."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from daemon_helpers import Daemon, Pty, count, free_udp_port, query, wait_until
from pymavlink import mavutil

pytestmark = pytest.mark.slow


class Relay(threading.Thread):
    """Copies what the simulator writes on one pty to another, which the daemon reads: two
    programs that each want a serial device path, joined back to back."""

    def __init__(self, src: Pty, dst: Pty) -> None:
        super().__init__(daemon=True)
        self.src, self.dst = src, dst
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            ready, _, _ = select.select([self.src.master], [], [], 0.1)
            if ready:
                try:
                    data = os.read(self.src.master, 4096)
                except OSError:
                    return
                self.dst.write(data)


def sim(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", "sim", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def test_recording_the_simulated_platform_and_helicopter(tmp_path: Path) -> None:
    db = tmp_path / "sim.sqlite"
    sim_side, daemon_side = Pty(tmp_path / "ttySIM"), Pty(tmp_path / "ttyGS")
    p_udp, p_heli = free_udp_port(), free_udp_port()
    args = [
        "--platform", f"udp:127.0.0.1:{p_udp}", "--platform", f"serial:{daemon_side.path}:57600",
        "--vehicle", f"udp:127.0.0.1:{p_heli}", "--db", str(db), "--status-interval", "1",
    ]  # fmt: skip
    relay = Relay(sim_side, daemon_side)
    relay.start()
    with Daemon(tmp_path, args) as d:
        d.wait_log(r"link=platform2 kind=up")
        platform = sim("platform", "--gs", f"udpout:127.0.0.1:{p_udp}",
                       "--gs", f"serial:{sim_side.path}:57600")  # fmt: skip
        heli = sim("heli", "--mavlink", f"udpout:127.0.0.1:{p_heli}")
        try:
            for link in ("platform", "platform2"):
                wait_until(lambda ln=link: count(db, "targets", "link = ?", ln) >= 40, 30, link)
                wait_until(lambda ln=link: count(db, "statuses", "link = ?", ln) >= 5, 30, link)
            wait_until(
                lambda: count(db, "vehicle_messages", "msg_type = 'HEARTBEAT'") >= 3, 30, "heli"
            )
        finally:
            for p in (platform, heli):
                p.send_signal(signal.SIGINT)
                p.wait(20)
        assert d.stop(signal.SIGTERM) == 0
    relay.stop.set()
    relay.join(2)
    assert query(db, "PRAGMA integrity_check") == [("ok",)]
    per_link = dict(query(db, "SELECT link, count(*) FROM targets GROUP BY link"))
    assert per_link["platform"] >= 40 and per_link["platform2"] >= 40
    assert count(db, "raw_chunks", "link = 'platform2'") > 0
    tlog = tmp_path / "heli.tlog"
    out = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "export", "--db", str(db), "--session", "1",
         "--format", "tlog", "--out", str(tlog)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    log = mavutil.mavlink_connection(str(tlog))
    types = []
    while (msg := log.recv_match()) is not None:
        types.append(msg.get_type())
    assert types.count("HEARTBEAT") == count(db, "vehicle_messages", "msg_type = 'HEARTBEAT'")
