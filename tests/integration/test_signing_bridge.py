"""Signing through the pilot against the signing simulated helicopter (a separate process).

The pilot signs everything it sends (``PilotConfig(signing_key=...)``), the vehicle link's
parser accepts only frames signed with the same key, and the pilot's ``SigningWatch`` turns a
refusal into one alarm line. With the right key the helicopter is heard and answers our
command; with another key, or with none, nothing it sends is trusted or nothing we send is
answered, and the alarm says which. ``deckhand bridge --backend mavsdk --signing-key`` is a
one-line error (MAVSDK's Python binding has no signing).
"""

from __future__ import annotations

import asyncio
import socket
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission import Record
from bridge.pilot.config import PilotConfig
from bridge.pilot.pilot import Pilot
from bridge.signing import REFUSED_LINE, load_key, sign_outgoing
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import LinkSpec, Station

WORD = "Zr8qkW3n_passphrase-for-the-test-only-0123"
DEADLINE_S = 25.0


@pytest.fixture
def key_file(tmp_path: Path) -> Path:
    f = tmp_path / "heli.key"
    f.write_text(WORD + "\n")
    return f


@pytest.fixture
def signing_sim(key_file: Path) -> Iterator[int]:
    """``deckhand sim heli --signing-key`` sending to a free loopback port."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    cmd = [sys.executable, "-m", "gcs.cli", "sim", "heli", "--mavlink",
           f"udpout:127.0.0.1:{port}", "--signing-key", str(key_file)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        yield port
    finally:
        proc.terminate()
        proc.wait(5)


async def fly(port: int, key: bytes | None, done: Callable[[Pilot], bool]) -> Pilot:
    """The pilot on a station with the vehicle link on ``port``, asking to arm each 2 s."""
    links = [LinkSpec("platform", "udp:127.0.0.1:0", "platform"),
             LinkSpec("vehicle", f"udp:127.0.0.1:{port}", "vehicle")]  # fmt: skip
    async with Station(links) as station:
        pilot = Pilot(station, config=PilotConfig(signing_key=key))
        task = asyncio.get_running_loop().create_task(pilot.run())
        loop = asyncio.get_running_loop()
        end = loop.time() + DEADLINE_S
        asked = -10.0
        try:
            while not done(pilot) and loop.time() < end:
                if loop.time() - asked >= 2.0:
                    asked = loop.time()
                    pilot.arm()
                await asyncio.sleep(0.1)
        finally:
            await pilot.stop()
            await asyncio.gather(task, return_exceptions=True)
        return pilot


def signing_alarms(pilot: Pilot) -> list[Record]:
    return [r for r in pilot.records if r.kind == "alarm" and r.name == "signing"]


def answered(pilot: Pilot) -> bool:
    parser = pilot.vehicle.parser
    return parser is not None and parser.signing_counts().acks > 0


async def test_right_key_is_heard_and_answered(signing_sim: int, key_file: Path) -> None:
    pilot = await fly(signing_sim, load_key(str(key_file)), answered)
    parser = pilot.vehicle.parser
    assert isinstance(parser, MavlinkParser) and parser.signing
    c = parser.signing_counts()
    assert c.acks > 0 and c.accepted > 0 and c.badsig_rejected == 0 and c.unsigned_rejected == 0
    assert pilot.mission.world.heartbeat_s is not None  # its HEARTBEAT reached the mission
    assert signing_alarms(pilot) == []
    assert pilot.sent["COMMAND_LONG"] >= 1 and pilot.mav.signing.sign_outgoing


async def test_another_key_is_refused_with_one_line(signing_sim: int) -> None:
    pilot = await fly(signing_sim, bytes(range(32)), lambda p: bool(signing_alarms(p)))
    (alarm,) = signing_alarms(pilot)
    assert alarm.detail == "the vehicle's signature does not match our key: check --signing-key"
    parser = pilot.vehicle.parser
    assert parser is not None and parser.signing_counts().badsig_rejected > 0
    assert parser.signing_counts().acks == 0
    assert pilot.mission.world.heartbeat_s is None  # nothing unverified reached the mission
    assert "signing: the vehicle's signature" in pilot.alarms[-1]


async def test_no_key_is_ignored_and_said_so(signing_sim: int) -> None:
    pilot = await fly(signing_sim, None, lambda p: bool(signing_alarms(p)))
    (alarm,) = signing_alarms(pilot)
    assert "signs its MAVLink and ignores our unsigned commands: give --signing-key" in (
        alarm.detail
    )
    parser = pilot.vehicle.parser
    assert parser is not None and parser.signing_counts().acks == 0


def forged_heartbeat() -> bytes:
    """An armed helicopter HEARTBEAT on the vehicle's own stream (link 0, system 1, component
    1), signed with another key and stamped 2^48-1, the largest timestamp there is."""
    mav = mavlink.MAVLink(None, 1, 1)
    sign_outgoing(mav, bytes(range(32)), link_id=0, timestamp=2**48 - 1)
    hb = mav.heartbeat_encode(mavlink.MAV_TYPE_HELICOPTER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                              mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 4, 4)  # fmt: skip
    return bytes(hb.pack(mav))


async def test_forged_timestamp_does_not_cut_the_vehicle_off(
    signing_sim: int, key_file: Path
) -> None:
    """Once the vehicle is heard, a forged frame on its stream arrives (``station.feed``: as if
    from the vehicle's own address, which a pinned UDP peer would not stop); the vehicle's
    genuine frames go on being accepted and one ``signing`` alarm says what was refused."""
    seen: dict[str, float] = {}

    def forge_then_wait(pilot: Pilot) -> bool:
        parser = pilot.vehicle.parser
        assert parser is not None
        world = pilot.mission.world
        if "t" not in seen:
            if world.heartbeat_s is not None:
                pilot.station.feed("vehicle", forged_heartbeat())
                seen["t"], seen["accepted"] = pilot.station.now(), parser.signing_counts().accepted
            return False
        heard_after = world.heartbeat_s is not None and world.heartbeat_s > seen["t"] + 2.0
        return heard_after and bool(signing_alarms(pilot))

    pilot = await fly(signing_sim, load_key(str(key_file)), forge_then_wait)
    parser = pilot.vehicle.parser
    assert parser is not None and "t" in seen
    c = parser.signing_counts()
    assert c.accepted > seen["accepted"] and (c.wrong_key_rejected, c.replay_rejected) == (1, 0)
    assert pilot.mission.world.heartbeat_s is not None
    assert pilot.mission.world.heartbeat_s > seen["t"] + 2.0  # still heard, seconds later
    assert not pilot.mission.world.armed  # the forged armed heartbeat was not believed
    assert [a.detail for a in signing_alarms(pilot)] == [REFUSED_LINE]


def test_bridge_refuses_mavsdk_with_a_key(key_file: Path) -> None:
    cmd = [sys.executable, "-m", "gcs.cli", "bridge", "--platform", "udp:127.0.0.1:0",
           "--vehicle", "udp:127.0.0.1:0", "--backend", "mavsdk", "--mode", "offboard",
           "--signing-key", str(key_file)]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "no MAVLink signing" in lines[0], out.stderr
