"""Signing in the running Station: the hook-up the pilot will use, against the signing sim heli.

``sign_outgoing`` on the MAVLink object that packs what ``station.send`` carries, and
``station.decoder("vehicle").require_signing(key)`` on the vehicle link's parser. With the right
key the vehicle's messages reach the subscribers and our command is answered; with another key
nothing from the vehicle gets through and the watch names the problem in one line.
"""

from __future__ import annotations

import asyncio
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.signing import SigningWatch, load_key, sign_outgoing
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import LinkSpec, Station, VehicleMessage

M = mavlink
WORD = "Zr8qkW3n_passphrase-for-the-test-only-0123"


@pytest.fixture
def key_file(tmp_path: Path) -> Path:
    f = tmp_path / "heli.key"
    f.write_text(WORD + "\n")
    return f


@pytest.fixture
def port_and_sim(key_file: Path) -> Iterator[int]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    cmd = [sys.executable, "-m", "gcs.cli", "sim", "heli", "--mavlink", f"udpout:127.0.0.1:{port}",
           "--signing-key", str(key_file)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        yield port
    finally:
        proc.terminate()
        proc.wait(5)


async def session(
    port: int, key: bytes, seconds: float = 15.0
) -> tuple[list[str], MavlinkParser, str | None]:
    """A station asking for AUTOPILOT_VERSION each 0.5 s, signed with ``key``, until an ACK
    or the watch's verdict (the simulator may be slow to start on a busy machine)."""
    mav = M.MAVLink(None, 255, 190)
    sign_outgoing(mav, key)
    got: list[str] = []
    async with Station([LinkSpec("vehicle", f"udp:127.0.0.1:{port}", "vehicle")]) as station:
        parser = station.decoder("vehicle")
        assert isinstance(parser, MavlinkParser)
        parser.require_signing(key)
        sub = station.subscribe("test", kinds=[VehicleMessage])
        watch = SigningWatch(signing=True, silence_s=2.0)
        loop = asyncio.get_running_loop()
        start = loop.time()
        while (now := loop.time() - start) < seconds and "COMMAND_ACK" not in got:
            if watch.problem() is not None:
                break
            hb = mav.heartbeat_encode(M.MAV_TYPE_GCS, 8, 0, 0, 0)
            req = mav.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
            if station.send("vehicle", hb.pack(mav) + req.pack(mav)):
                watch.command_sent(now)
            await asyncio.sleep(0.5)
            got += [e.msg.get_type() for e in sub.drain() if isinstance(e, VehicleMessage)]
            watch.observe(parser.signing_counts(), loop.time() - start)
        return got, parser, watch.problem()


async def test_station_with_the_right_key(port_and_sim: int, key_file: Path) -> None:
    got, parser, problem = await session(port_and_sim, load_key(str(key_file)))
    assert "HEARTBEAT" in got and "COMMAND_ACK" in got
    c = parser.signing_counts()
    assert c.accepted > 0 and c.badsig_rejected == 0 and problem is None


async def test_station_with_another_key(port_and_sim: int) -> None:
    got, parser, problem = await session(port_and_sim, bytes(range(32)))
    assert got == []  # nothing from the vehicle reaches the subscribers
    assert parser.signing_counts().badsig_rejected > 0
    assert problem is not None and "does not match our key" in problem
