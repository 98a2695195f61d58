"""SIGTERM to ``deckhand bridge`` mid-flight: the helicopter is handed to its safe mode first.

``deckhand bridge``, ``deckhand sim platform`` and ``deckhand sim heli`` run as three processes
on loopback UDP at real time. The helicopter has a second MAVLink link to this test, which
listens as a ground station would. Once the mission is over the platform, SIGTERM: the bridge
must command the ``--fault-action`` (land), log the autopilot's answer and exit 0, and the
helicopter must go on in LAND after the bridge has gone (with ArduPilot's FS_GCS_ENABLE at its
default 0 nothing else would have moved it: it hovered for minutes with a bucket).
"""

from __future__ import annotations

import json
import signal
import socket
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from test_bridge import free_udp_port, seed_survey, states

from bridge.modes import mode_number
from sim_vehicle.platform.world import PlatformSim

pytestmark = pytest.mark.timeout(120)
OURS = (255, 190)  # the bridge's MAVLink identity (PilotConfig)


def _drain(sock: socket.socket) -> None:
    """Drop every datagram already queued (what the helicopter said before now)."""
    sock.setblocking(False)
    try:
        while sock.recv(65536):
            pass
    except BlockingIOError:
        pass


def _next_heartbeat(sock: socket.socket, timeout_s: float = 10.0) -> object:
    """The next HEARTBEAT the helicopter sends."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    sock.settimeout(0.5)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            data = sock.recv(65536)
        except TimeoutError:
            continue
        for msg in parser.parse_buffer(data) or []:
            if msg.get_type() == "HEARTBEAT":
                return msg
    raise AssertionError("no heartbeat from the helicopter")


def _acks(db: Path) -> list[dict[str, int]]:
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "select fields from vehicle_messages where msg_type = 'COMMAND_ACK' order by id"
        ).fetchall()
    return [json.loads(f) for (f,) in rows]


def test_sigterm_mid_flight_lands_the_helicopter_and_waits_for_its_answer(
    tmp_path: Path, python_exe: str, procs: list[subprocess.Popen[str]]
) -> None:
    db = tmp_path / "bridge.sqlite"
    url = f"sqlite:///{db}"
    seed_survey(url)
    pport, vport, watch = free_udp_port(), free_udp_port(), free_udp_port()
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", watch))
    sim = PlatformSim()
    lat, lon = sim.latlon(*sim.takeoff_ne_m)
    cli = [python_exe, "-m", "gcs.cli"]
    bridge = subprocess.Popen(
        [*cli, "bridge", "--platform", f"udp:127.0.0.1:{pport}", "--vehicle",
         f"udp:127.0.0.1:{vport}", "--db", url, "--start", "--fault-action", "land"],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    procs.append(bridge)
    time.sleep(0.5)  # let the bridge bind its ports before the simulators send
    procs.append(subprocess.Popen(
        [*cli, "sim", "platform", "--gs", f"udpout:127.0.0.1:{pport}"],
        stderr=subprocess.DEVNULL, text=True,
    ))  # fmt: skip
    procs.append(subprocess.Popen(
        [*cli, "sim", "heli", "--mavlink", f"udpout:127.0.0.1:{vport}", "--mavlink",
         f"udpout:127.0.0.1:{watch}", "--home", f"{lat},{lon},{sim.geometry.ground_alt_m}",
         "--param", "SIM_GPS_DELAY=1", "--param", "H_RSC_RUNUP_TIME=2"],
        stderr=subprocess.DEVNULL, text=True,
    ))  # fmt: skip
    deadline = time.monotonic() + 60
    while "transit" not in states(db) and time.monotonic() < deadline:
        assert bridge.poll() is None, bridge.communicate()[1]
        time.sleep(0.5)
    assert "transit" in states(db)
    bridge.send_signal(signal.SIGTERM)
    _, err = bridge.communicate(timeout=30)
    _drain(listener)
    assert bridge.returncode == 0, err
    assert "deckhand bridge: land: the helicopter reports LAND" in err, err
    assert "no COMMAND_ACK" not in err
    land = [a for a in _acks(db) if a["command"] == mavlink.MAV_CMD_NAV_LAND]
    assert land and (land[-1]["target_system"], land[-1]["target_component"]) == OURS
    assert land[-1]["result"] == mavlink.MAV_RESULT_ACCEPTED
    hb = _next_heartbeat(listener)  # after the bridge has gone
    land_mode = mode_number(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, "LAND")
    assert hb.custom_mode == land_mode  # type: ignore[attr-defined]
    listener.close()
