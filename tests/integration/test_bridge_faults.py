"""``deckhand bridge`` never exits on its own after a fault: it keeps the heartbeat going until
it is signalled (a subprocess on real loopback UDP, and ``_fly`` in-process)."""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import signal
import socket
import sqlite3
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from hostile_run import platform_frame
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge import clock
from bridge.pilot.config import PilotConfig
from bridge.pilot.mavlink_side import pack_next
from bridge.pilot.pilot import Pilot
from bridge.station.station import LinkSpec, Station
from gcs.commands.bridge import _fly
from gcs.runtime.core import Runtime
from gcs.runtime.recording import MissionRecording
from gcs.storage.db import open_database
from protocol import Targets, encode
from protocol.codec import TARGETS_LAYOUT

pytestmark = pytest.mark.timeout(120)
POINTS = tuple((32.0 + k * 1e-5, -117.0) for k in range(8))


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def alarms(db: Path) -> list[str]:
    try:
        with sqlite3.connect(db) as conn:
            rows = conn.execute("select detail from events where kind = 'mission.alarm'").fetchall()
    except sqlite3.OperationalError:  # not created yet
        return []
    return [json.loads(d)["name"] for (d,) in rows]


def gcs_heartbeats(sock: socket.socket, seconds: float) -> int:
    """GCS HEARTBEATs the bridge sends to this socket within ``seconds`` of real time."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    end, count = time.monotonic() + seconds, 0
    while time.monotonic() < end:
        sock.settimeout(max(end - time.monotonic(), 0.01))
        try:
            data = sock.recv(65536)
        except TimeoutError:
            break
        for m in parser.parse_buffer(data) or []:
            count += m.get_type() == "HEARTBEAT" and m.type == mavlink.MAV_TYPE_GCS
    return count


def test_the_bridge_keeps_heartbeating_after_a_frame_that_raised(
    tmp_path: Path, python_exe: str
) -> None:
    """An Inf latitude raised ValueError in the jump gate and the bridge exited 1."""
    db = tmp_path / "bridge.sqlite"
    pport, vport = free_udp_port(), free_udp_port()
    bridge = subprocess.Popen(
        [python_exe, "-m", "gcs.cli", "bridge", "--platform", f"udp:127.0.0.1:{pport}",
         "--vehicle", f"udp:127.0.0.1:{vport}", "--db", f"sqlite:///{db}"],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    platform = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        heli = mavlink.MAVLink(None, 1, 1)
        beat = heli.heartbeat_encode(
            mavlink.MAV_TYPE_HELICOPTER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 3
        )
        deadline = time.monotonic() + 30
        while gcs_heartbeats(vehicle, 0.0) == 0 and time.monotonic() < deadline:
            assert bridge.poll() is None, bridge.communicate()[1]
            vehicle.sendto(pack_next(beat, heli), ("127.0.0.1", vport))  # the bridge answers us
            if gcs_heartbeats(vehicle, 1.0):
                break
        good = encode(Targets(POINTS, 0.0, 0.0, 0.0), 1)
        bad = platform_frame(1, TARGETS_LAYOUT.pack(math.inf, -117.0, *([0] * 17)), 2)
        while time.monotonic() < deadline:
            platform.sendto(good + bad, ("127.0.0.1", pport))
            seen = alarms(db)
            # Today the frame reaches the supervisor; with the values checked at the decoder it
            # is refused there: either way an alarm, and the bridge flies on.
            if "internal fault" in seen or "invalid values" in seen:
                break
            assert bridge.poll() is None, bridge.communicate()[1]
            time.sleep(0.3)
        else:
            raise AssertionError(f"no alarm for the bad frame: {alarms(db)}")
        assert gcs_heartbeats(vehicle, 3.5) >= 2  # the heartbeat goes on at 1 Hz
        assert bridge.poll() is None
        bridge.send_signal(signal.SIGTERM)
        _, err = bridge.communicate(timeout=20)
    finally:
        vehicle.close()
        platform.close()
        if bridge.poll() is None:
            bridge.kill()
            bridge.wait()
    assert bridge.returncode == 0, err
    if "internal fault" in alarms(db):
        assert "Traceback" in err and "math domain error" in err
        assert "safe state" in alarms(db)


def test_a_pilot_run_that_raises_is_run_again_until_a_signal(tmp_path: Path) -> None:
    """``_fly`` with a pilot whose run raises at once: a fault, the heartbeat, no exit."""
    seen: dict[str, Any] = {}
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    port = sink.getsockname()[1]

    async def main() -> None:
        links = [LinkSpec("platform", "udp:127.0.0.1:0", "platform"),
                 LinkSpec("vehicle", f"udpout:127.0.0.1:{port}", "vehicle")]  # fmt: skip
        station = Station(links, silence_s=None)
        engine = open_database(str(tmp_path / "fly.sqlite"))
        recording = MissionRecording(engine, station, links, source="bridge")
        await station.start()
        await recording.start()
        pilot = Pilot(station, config=PilotConfig(fault_action="return"))
        recording.attach(pilot)
        real_start, calls = pilot.vehicle.start, []

        def start_once_broken(now: float) -> None:
            calls.append(now)
            if len(calls) == 1:
                raise OSError("the pilot broke as it started")
            real_start(now)

        pilot.vehicle.start = start_once_broken  # type: ignore[method-assign]

        async def signal_later() -> None:
            await asyncio.sleep(10.0)
            seen["heartbeats"] = pilot.sent.get("HEARTBEAT", 0)
            seen["records"] = list(pilot.records)
            os.kill(os.getpid(), signal.SIGTERM)

        later = asyncio.create_task(signal_later())
        seen["code"] = await _fly(
            argparse.Namespace(start=False), Runtime(station, recording, pilot)
        )
        seen["returned_at"] = asyncio.get_running_loop().time()
        seen["signalled"] = later.done()
        engine.dispose()

    try:
        clock.run(main(), speedup=None)
    finally:
        sink.close()
    assert seen["signalled"], f"_fly returned on its own at {seen['returned_at']:.1f} s"
    assert seen["code"] == 0
    records = seen["records"]
    faults = [r.detail for r in records if r.name == "internal fault"]
    assert faults == ["the pilot's run: OSError: the pilot broke as it started"]
    assert [r.detail for r in records if r.name == "safe state"] == [
        "return: internal fault in the pilot's run"
    ]
    assert seen["heartbeats"] >= 8
