"""The logging daemon in a subprocess, on real sockets and a real pseudo-terminal.

Real time (it is a daemon on real links): a 5 s silence of every sender, the serial device
removed and re-created, then SIGTERM; and SIGTERM with everything still in the buffers.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from daemon_helpers import Daemon, Pty, Senders, count, free_udp_port, query, wait_until

pytestmark = pytest.mark.slow


def test_records_three_links_through_a_silence_and_a_device_swap(tmp_path: Path) -> None:
    db = tmp_path / "rec.sqlite"
    pty = Pty(tmp_path / "ttyPLAT")
    p_udp, p_heli = free_udp_port(), free_udp_port()
    args = [
        "--platform", f"udp:127.0.0.1:{p_udp}",
        "--platform", f"serial:{pty.path}:57600",
        "--vehicle", f"udp:127.0.0.1:{p_heli}",
        "--db", str(db), "--status-interval", "1", "--silence", "1",
    ]  # fmt: skip
    with Daemon(tmp_path, args) as d:
        d.wait_log(r"started session=1")
        d.wait_log(r"link=platform2 kind=up")
        senders = Senders(p_udp, p_heli, pty).start()
        for link in ("platform", "platform2"):
            wait_until(lambda ln=link: count(db, "targets", "link = ?", ln) >= 20, 20, link)
        wait_until(lambda: count(db, "vehicle_positions") >= 10, 20, "helicopter rows")
        d.wait_log(r"status session=1 rows=\d+ .*platform: .*msg/s")

        senders.paused.set()
        time.sleep(5.0)  # the scenario itself: every sender quiet for 5 s
        senders.paused.clear()
        wait_until(lambda: count(db, "events", "kind = 'link.active'") >= 3, 20, "3 actives")
        gaps = query(db, "SELECT source, detail FROM events WHERE kind = 'link.active'")
        assert {src for src, _ in gaps} == {"platform", "platform2", "vehicle"}
        assert all(4.5 <= float(_gap(detail)) < 30 for _, detail in gaps)
        assert count(db, "events", "kind = 'link.silent'") >= 3

        mark = len(d.text())
        pty.remove()
        d.wait_log(r"link=platform2 kind=(down|error)", after=mark)
        before = count(db, "targets", "link = 'platform2'")
        pty.create()
        d.wait_log(r"link=platform2 kind=up", after=mark)
        wait_until(
            lambda: count(db, "targets", "link = 'platform2'") > before + 10, 20, "serial again"
        )
        senders.paused.set()
        assert not senders.received_anything() and pty.read_all() == b""  # passive
        assert d.stop(signal.SIGTERM) == 0
    sent = senders.sent
    senders.close()
    assert d.text().count("Traceback") == 0 and "stopped session=1" in d.text()
    assert count(db, "targets", "link = 'platform'") == sent["platform"]
    assert count(db, "vehicle_messages") == sent["heli"]
    assert count(db, "sessions", "ended_at_s IS NOT NULL") == 1
    downs = count(db, "events", "source = 'platform2' AND kind IN ('link.down', 'link.error')")
    assert downs >= 1


def _queued(log: str) -> int:
    """Events waiting for the next commit, from the daemon's last status line."""
    found = re.findall(r"status session=1 rows=0 pending=0 queued=(\d+) ", log)
    return int(found[-1]) if found else 0


def _gap(detail: object) -> float:
    import json

    return float(json.loads(str(detail))["gap_s"])


def test_sigterm_writes_everything_still_buffered(tmp_path: Path) -> None:
    db = tmp_path / "flush.sqlite"
    config = tmp_path / "deckhand.toml"
    config.write_text("[recorder]\ncommit_interval_s = 3600.0\n")
    p_udp, p_heli = free_udp_port(), free_udp_port()
    args = [
        "--config", str(config), "--platform", f"udp:127.0.0.1:{p_udp}",
        "--vehicle", f"udp:127.0.0.1:{p_heli}", "--db", str(db), "--status-interval", "0.5",
    ]  # fmt: skip
    n = 60
    with Daemon(tmp_path, args) as d:
        d.wait_log(r"started session=1")
        senders = Senders(p_udp, p_heli).start(limit=n)
        wait_until(lambda: senders.sent["platform"] == n and senders.sent["heli"] == n, 20, "sent")
        # every frame received and queued: its raw chunk and its decoded message (+ link events)
        wait_until(lambda: _queued(d.text()) >= 4 * n, 30, f"{4 * n} events queued")
        assert count(db, "targets") == 0  # nothing committed yet: all of it is in the buffers
        assert d.stop(signal.SIGTERM) == 0
    senders.close()
    assert count(db, "targets") == n and count(db, "vehicle_messages") == n
    assert count(db, "raw_chunks") == 2 * n
    assert query(db, "PRAGMA integrity_check") == [("ok",)]


def test_the_daemon_never_loads_textual() -> None:
    code = (
        "import sys, gcs.commands.log, gcs.recorder, gcs.live_recording, gcs.storage.export, "
        "gcs.commands.replay, gcs.commands.import_, gcs.commands.export, gcs.commands.sessions; "
        "import bridge.station.station; print('textual' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
