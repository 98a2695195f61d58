"""MAVProxy, headless, connects to the ardupilot flavour: sees the vehicle, its mode, parameters."""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest


def read_until(p: subprocess.Popen[bytes], needles: list[str], timeout_s: float) -> str:
    """Collect MAVProxy's output until every needle has appeared (or the time is up)."""
    assert p.stdout is not None
    seen = ""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not all(n in seen for n in needles):
        ready, _, _ = select.select([p.stdout], [], [], 0.5)
        if ready:
            chunk = os.read(p.stdout.fileno(), 65536)
            if not chunk:
                break
            seen += chunk.decode("utf-8", "replace")
    return seen


def test_mavproxy_sees_vehicle_and_mode(sim_heli: Any, udp_port: int, tmp_path: Path) -> None:
    exe = shutil.which("mavproxy.py")
    if exe is None:
        pytest.skip("MAVProxy is not installed")
    sim_heli("--mavlink", f"udpout:127.0.0.1:{udp_port}", "--param", "SIM_GPS_DELAY=1")
    cmd = [exe, f"--master=udpin:127.0.0.1:{udp_port}", "--non-interactive",
           f"--state-basedir={tmp_path}"]  # fmt: skip
    p = subprocess.Popen(cmd, cwd=tmp_path, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT)  # fmt: skip
    try:
        out = read_until(p, ["Detected vehicle", "Mode STABILIZE", "parameters"], 40)
    finally:
        p.terminate()
        try:
            p.wait(5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    assert "Detected vehicle 1:1" in out, out[-2000:]
    assert "Mode STABILIZE" in out, out[-2000:]
    assert "Received" in out and "parameters" in out, out[-2000:]
