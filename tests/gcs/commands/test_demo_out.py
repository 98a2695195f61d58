"""``deckhand demo --out URL``: the demo shares its vehicle traffic as the bridge does. A real
``deckhand demo`` subprocess on the virtual clock, a pymavlink client on the endpoint."""

from __future__ import annotations

import select
import socket
import subprocess
from pathlib import Path
from typing import Any

import pytest
from cli_helpers import DECKHAND, deckhand, environ, one_error_line
from pymavlink.dialects.v20 import ardupilotmega as mavlink

M = mavlink
pytestmark = pytest.mark.timeout(240)


def test_a_client_on_the_demos_endpoint_sees_the_helicopter_and_the_platform(
    tmp_path: Path,
) -> None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    url = f"udpout:127.0.0.1:{sock.getsockname()[1]}?name=qgc"
    proc = subprocess.Popen(
        [DECKHAND, "demo", "--headless", "--duration", "30", "--out", url],
        cwd=tmp_path, env=environ(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    reader = M.MAVLink(None)
    reader.robust_parsing = True
    got: list[Any] = []
    while proc.poll() is None:  # read as it comes: the socket's buffer would overflow
        if select.select([sock], [], [], 0.2)[0]:
            got += [m for m in reader.parse_buffer(sock.recv(65536)) or []
                    if m.get_type() != "BAD_DATA"]  # fmt: skip
    _out, err = proc.communicate(timeout=60)
    sock.close()
    assert proc.returncode == 1, err  # ended by --duration, not all four buckets delivered
    beats = {(m.get_srcSystem(), m.type) for m in got if m.get_type() == "HEARTBEAT"}
    assert (1, M.MAV_TYPE_HELICOPTER) in beats  # the simulated helicopter
    assert (17, M.MAV_TYPE_GROUND_ROVER) in beats  # and the platform as a vehicle
    kinds = {m.get_type() for m in got if m.get_srcSystem() == 1}
    assert {"GLOBAL_POSITION_INT", "ATTITUDE", "SYS_STATUS"} <= kinds, kinds


def test_a_bad_endpoint_is_one_line(tmp_path: Path) -> None:
    done = deckhand("demo", "--headless", "--out", "udpout:127.0.0.1:1?readonly=2", cwd=tmp_path)
    assert done.returncode == 2
    assert "readonly" in one_error_line(done, "demo")
    done = deckhand("demo", "--headless", "--backend", "mavsdk", "--flavor", "px4",
                    "--speedup", "1", "--out", "udpout:127.0.0.1:1", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 2 and "pymavlink" in one_error_line(done, "demo")
