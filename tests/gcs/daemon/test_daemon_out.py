"""``deckhand log --out``: another ground station shares the vehicle link of the daemon; what it
sends is recorded under its link's name; a bad endpoint is one line and exit 2."""

from __future__ import annotations

import signal
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

from daemon_helpers import Daemon, free_udp_port
from pymavlink.dialects.v20 import ardupilotmega as mavlink

M = mavlink


def _socket() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(20)
    return s


def test_the_daemon_routes_and_records_an_endpoint(tmp_path: Path) -> None:
    db, p_heli = tmp_path / "out.sqlite", free_udp_port()
    heli, gcs = _socket(), _socket()
    args = [
        "--vehicle", f"udp:127.0.0.1:{p_heli}", "--db", str(db),
        "--out", f"udpout:127.0.0.1:{gcs.getsockname()[1]}?name=qgc", "--status-interval", "0.5",
    ]  # fmt: skip
    heli_mav, gcs_mav = M.MAVLink(None, 1, 1), M.MAVLink(None, 255, 190)
    with Daemon(tmp_path, args) as d:
        d.wait_log(r"started session=1")
        beat = heli_mav.heartbeat_encode(M.MAV_TYPE_HELICOPTER, 3, 1, 0, M.MAV_STATE_ACTIVE)
        heli.sendto(beat.pack(heli_mav), ("127.0.0.1", p_heli))
        data, daemon_side = gcs.recvfrom(4096)  # the helicopter's heartbeat, forwarded
        assert M.MAVLink(None).parse_buffer(data)[0].get_srcSystem() == 1
        ask = gcs_mav.param_request_list_encode(1, 1)
        gcs.sendto(ask.pack(gcs_mav), daemon_side)
        got = M.MAVLink(None).parse_buffer(heli.recvfrom(4096)[0])
        assert got[0].get_type() == "PARAM_REQUEST_LIST"  # the endpoint's request reached it
        d.wait_log(r"qgc: [0-9.]+ msg/s .* out [0-9.]+ msg/s refused 0")
        assert d.stop(signal.SIGTERM) == 0
    heli.close()
    gcs.close()
    with sqlite3.connect(db) as conn:
        rows = conn.execute("SELECT link FROM vehicle_messages").fetchall()
        roles = dict(conn.execute("SELECT name, role FROM session_links").fetchall())
    assert ("qgc",) in rows and roles["qgc"] == "endpoint"


def test_a_bad_endpoint_is_one_line_and_exit_2(tmp_path: Path) -> None:
    for out, why in [
        ("udpout:127.0.0.1:14550?types=NOPE", "unknown message 'NOPE'"),
        ("udpout:127.0.0.1:14550", "--out needs the vehicle link"),
    ]:
        run = subprocess.run(
            [sys.executable, "-m", "gcs.cli", "log", "--platform", "udp:127.0.0.1:0",
             "--db", str(tmp_path / "x.sqlite"), "--out", out],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert run.returncode == 2 and run.stderr.count("\n") == 1 and why in run.stderr
        assert not (tmp_path / "x.sqlite").exists()
