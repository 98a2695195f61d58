"""``deckhand bridge --backend mavsdk`` against the simulator's px4 flavour (two processes).

MAVSDK opens the vehicle URL itself (the station keeps only the platform link): the mission
hears the helicopter's heartbeat and position through MAVSDK's telemetry. No platform runs, so
the preflight waits for it; the bridge stops cleanly on SIGTERM.
"""

from __future__ import annotations

import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(90)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def heard(text: str) -> bool:
    lines = [line for line in text.splitlines() if "preflight waiting" in line]
    return bool(lines) and not any(
        p in lines[-1] for p in ("no vehicle heartbeat", "no vehicle position")
    )


def test_bridge_hears_px4_through_mavsdk(
    tmp_path: Path, python_exe: str, procs: list[subprocess.Popen[bytes]]
) -> None:
    vport = free_udp_port()
    cli = [python_exe, "-m", "gcs.cli"]
    log = tmp_path / "bridge.err"
    with log.open("wb") as err:
        bridge = subprocess.Popen(
            [*cli, "bridge", "--platform", f"udp:127.0.0.1:{free_udp_port()}", "--vehicle",
             f"udp:127.0.0.1:{vport}", "--backend", "mavsdk", "--mode", "offboard", "--db",
             f"sqlite:///{tmp_path / 'b.sqlite'}", "--start"],
            stderr=err, stdout=subprocess.DEVNULL,
        )  # fmt: skip
    procs.append(bridge)
    procs.append(subprocess.Popen(
        [*cli, "sim", "heli", "--flavor", "px4", "--mavlink", f"udpout:127.0.0.1:{vport}"],
        stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
    ))  # fmt: skip
    deadline = time.monotonic() + 45
    while not heard(log.read_text()) and time.monotonic() < deadline:
        assert bridge.poll() is None, log.read_text()
        time.sleep(0.2)
    bridge.send_signal(signal.SIGTERM)
    bridge.wait(timeout=20)
    text = log.read_text()
    assert heard(text), text
    assert bridge.returncode == 0, text
    assert "stopped phase=preflight" in text
