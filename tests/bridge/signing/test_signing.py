"""Signing on the helicopter link: keys, the parser's refusals, and the simulated vehicle.

The vehicle runs as ``deckhand sim heli --signing-key FILE`` in a subprocess on loopback UDP;
we talk to it with a pymavlink object signed (or not) by ``bridge.signing`` and read it with
the station's ``MavlinkParser``.
"""

from __future__ import annotations

import hashlib
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from pymavlink.dialects.v10 import ardupilotmega as mavlink1
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.signing import (
    REFUSED_LINE,
    KeyError_,
    SigningCounts,
    SigningWatch,
    advance_timestamp,
    key_from_bytes,
    load_key,
    sign_outgoing,
    signing_timestamp_now,
)
from bridge.station.mavlink_parser import MavlinkParser
from sim_vehicle.heli import signing as sim_signing

KEY = bytes(range(32))
OTHER = bytes(range(1, 33))
M = mavlink
LAST_TIMESTAMP = 2**48 - 1  # the largest a signature block can carry


def heartbeat(mav: mavlink.MAVLink) -> bytes:
    return bytes(mav.heartbeat_encode(M.MAV_TYPE_GCS, 8, 0, 0, 0).pack(mav))


def signed_mav(key: bytes | None, sysid: int = 1) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, sysid, 1)
    if key is not None:
        sign_outgoing(mav, key, link_id=3)
    return mav


# --- keys --------------------------------------------------------------------------------


def test_key_formats(tmp_path: Path) -> None:
    assert key_from_bytes(KEY) == KEY
    assert key_from_bytes(KEY.hex().encode() + b"\n") == KEY
    assert key_from_bytes(b"correct horse\n") == hashlib.sha256(b"correct horse").digest()
    with pytest.raises(KeyError_, match="empty"):
        key_from_bytes(b"  \n")
    with pytest.raises(KeyError_, match="cannot read signing key"):
        load_key(str(tmp_path / "missing.key"))
    f = tmp_path / "k"
    f.write_bytes(KEY)
    assert load_key(str(f)) == KEY
    assert sim_signing.load_key is load_key  # one format for the sim and the bridge


def test_passphrase_key_is_mavproxys(tmp_path: Path) -> None:
    """A one-word passphrase file gives the key MAVProxy's ``signing setup WORD`` gives."""
    from MAVProxy.modules.mavproxy_signing import SigningModule

    word = "kq3Vd8_P0wLsXz1-aBcDeFgHiJkLmNoPqRsTuVwXyZ0"
    f = tmp_path / "heli.key"
    f.write_text(word + "\n")
    assert load_key(str(f)) == SigningModule.passphrase_to_key(None, word)


def test_sign_outgoing_rules() -> None:
    with pytest.raises(KeyError_, match="32 bytes"):
        sign_outgoing(mavlink.MAVLink(None), b"short")
    with pytest.raises(KeyError_, match="link id"):
        sign_outgoing(mavlink.MAVLink(None), KEY, link_id=256)
    before = signing_timestamp_now()
    mav = signed_mav(KEY)
    frame = heartbeat(mav)
    assert frame[2] & 0x01 and frame[-13] == 3  # signed, link id 3
    assert mav.signing.timestamp >= before
    mav.signing.timestamp = 5
    assert advance_timestamp(mav) >= before  # back to the wall clock, never below it


# --- the parser --------------------------------------------------------------------------


def test_parser_accepts_right_key_and_counts_the_rest() -> None:
    parser = MavlinkParser()
    parser.require_signing(KEY)
    good = heartbeat(signed_mav(KEY))
    bad = heartbeat(signed_mav(OTHER, sysid=2))
    unsigned = heartbeat(signed_mav(None, sysid=3))
    v1 = bytes(
        mavlink1.MAVLink(None, 4, 1)
        .heartbeat_encode(6, 8, 0, 0, 0)
        .pack(mavlink1.MAVLink(None, 4, 1))
    )
    assert v1[0] == 0xFE
    msgs = parser.feed(bad + unsigned + v1 + good)
    assert [m.get_srcSystem() for m in msgs] == [1]
    c = parser.signing_counts()
    assert (c.accepted, c.badsig_rejected, c.unsigned_rejected, c.mavlink1_rejected) == (1, 1, 1, 1)
    assert parser.stats.crc_errors == 0 and parser.stats.bad_headers == 0


def test_replayed_frame_refused() -> None:
    parser = MavlinkParser()
    parser.require_signing(KEY)
    frame = heartbeat(signed_mav(KEY))
    assert len(parser.feed(frame)) == 1
    assert parser.feed(frame) == []  # same timestamp again: a replay
    assert parser.signing_counts().badsig_rejected == 1


def test_replay_and_wrong_key_counted_apart() -> None:
    parser = MavlinkParser()
    parser.require_signing(KEY)
    frame = heartbeat(signed_mav(KEY))
    parser.feed(frame + frame + heartbeat(signed_mav(OTHER)))
    c = parser.signing_counts()
    assert (c.accepted, c.replay_rejected, c.wrong_key_rejected, c.badsig_rejected) == (1, 1, 1, 2)


def forged(sysid: int = 1, component: int = 1, link_id: int = 3) -> bytes:
    """A heartbeat on the stream (link_id, sysid, component), signed with another key and
    stamped with the last timestamp there is."""
    mav = mavlink.MAVLink(None, sysid, component)
    sign_outgoing(mav, OTHER, link_id=link_id, timestamp=LAST_TIMESTAMP)
    return heartbeat(mav)


def test_forged_timestamp_does_not_lock_the_stream_out() -> None:
    """pymavlink stores a frame's timestamp before it checks the signature: one forged frame
    stamped 2^48-1 would make every genuine frame of that stream after it a replay."""
    parser = MavlinkParser()
    parser.require_signing(KEY)
    genuine = signed_mav(KEY)  # link 3, system 1, component 1: the forged frame's stream
    assert len(parser.feed(heartbeat(genuine))) == 1
    assert parser.feed(forged()) == []
    assert len(parser.feed(b"".join(heartbeat(genuine) for _ in range(5)))) == 5
    c = parser.signing_counts()
    assert (c.accepted, c.wrong_key_rejected, c.replay_rejected) == (6, 1, 0)
    assert parser.mav.signing.timestamp < LAST_TIMESTAMP  # ours was not pushed ahead either


def test_forged_frame_first_on_a_new_stream() -> None:
    parser = MavlinkParser()
    parser.require_signing(KEY)
    assert parser.feed(forged()) == []
    assert len(parser.feed(heartbeat(signed_mav(KEY)))) == 1


def test_without_signing_mavlink1_and_unsigned_pass() -> None:
    parser = MavlinkParser()
    mav1 = mavlink1.MAVLink(None, 4, 1)
    msgs = parser.feed(
        bytes(mav1.heartbeat_encode(6, 8, 0, 0, 0).pack(mav1)) + heartbeat(signed_mav(KEY))
    )
    assert len(msgs) == 2 and parser.signing_counts().signed == 1


# --- the watch (pure) ----------------------------------------------------------------------


def test_watch_lines() -> None:
    w = SigningWatch(signing=True, silence_s=3.0)
    assert w.observe(SigningCounts(signed=5, accepted=5), 0.0) is None
    w.command_sent(1.0)
    assert w.observe(SigningCounts(signed=9, accepted=9), 4.5) is not None
    assert w.observe(SigningCounts(signed=10, accepted=10, acks=1), 4.6) is None
    w2 = SigningWatch(signing=True)
    assert "does not match" in (w2.observe(SigningCounts(signed=3, badsig_rejected=3), 1.0) or "")
    w3 = SigningWatch(signing=True)
    assert "does not sign" in (w3.observe(SigningCounts(unsigned_rejected=3), 1.0) or "")
    w5 = SigningWatch(signing=True)
    assert "behind ours" in (w5.observe(SigningCounts(3, 0, 0, 3, replay_rejected=3), 1.0) or "")
    w6 = SigningWatch(signing=True)  # the vehicle verifies, someone else's frames do not
    assert w6.observe(SigningCounts(signed=9, accepted=9), 1.0) is None
    assert w6.observe(SigningCounts(signed=10, accepted=9, badsig_rejected=1), 2.0) == REFUSED_LINE
    assert w6.observe(SigningCounts(20, 15, 0, 5, replay_rejected=2), 3.0) == REFUSED_LINE
    w4 = SigningWatch(signing=False)
    w4.command_sent(0.0)
    assert w4.observe(SigningCounts(signed=3), 1.0) is None
    assert "--signing-key" in (w4.observe(SigningCounts(signed=9), 3.0) or "")


# --- against the simulated helicopter --------------------------------------------------------


@pytest.fixture
def vehicle(tmp_path: Path) -> Iterator[socket.socket]:
    """A signing sim heli sending to a bound loopback socket; the socket is yielded."""
    key_file = tmp_path / "heli.key"
    key_file.write_text(KEY.hex() + "\n")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.2)
    port = sock.getsockname()[1]
    cmd = [sys.executable, "-m", "gcs.cli", "sim", "heli", "--mavlink", f"udpout:127.0.0.1:{port}",
           "--signing-key", str(key_file), "--param", "SIM_GPS_DELAY=1"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        yield sock
    finally:
        proc.terminate()
        proc.wait(5)
        sock.close()


def talk(
    sock: socket.socket, key: bytes | None, seconds: float = 15.0, first: bytes = b""
) -> tuple[MavlinkParser, str | None]:
    """Ask for AUTOPILOT_VERSION every 0.5 s; stop at the first ACK, once the watch has a
    verdict, or after ``seconds`` (the simulator may be slow to start on a busy machine).
    ``first`` is sent once, before anything else, when the vehicle is first heard."""
    parser = MavlinkParser()
    if key is not None:
        parser.require_signing(key, timestamp=0)
    gcs = signed_mav(key, sysid=255)
    watch = SigningWatch(signing=key is not None, silence_s=2.0)
    peer: tuple[str, int] | None = None
    start = time.monotonic()
    last_sent = -1.0
    while (now := time.monotonic() - start) < seconds and parser.stats.acks == 0:
        if watch.problem() is not None:
            break
        try:
            data, peer = sock.recvfrom(65536)
            parser.feed(data)
        except TimeoutError:
            pass
        if peer is not None and first:
            sock.sendto(first, peer)
            first = b""
        if peer is not None and now - last_sent >= 0.5:
            req = gcs.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
            sock.sendto(heartbeat(gcs) + bytes(req.pack(gcs)), peer)
            watch.command_sent(now)
            last_sent = now
        watch.observe(parser.signing_counts(), now)
    return parser, watch.problem()


def test_right_key_accepted(vehicle: socket.socket) -> None:
    parser, problem = talk(vehicle, KEY)
    c = parser.signing_counts()
    assert c.acks >= 1 and c.accepted > 0 and problem is None
    assert c.badsig_rejected == 0 and c.unsigned_rejected == 0


def test_no_key_refused(vehicle: socket.socket) -> None:
    parser, problem = talk(vehicle, None)
    c = parser.signing_counts()
    assert c.acks == 0 and c.signed > 0  # we hear it, it ignores us
    assert problem is not None and "--signing-key" in problem


def test_other_key_refused(vehicle: socket.socket) -> None:
    parser, problem = talk(vehicle, OTHER)
    c = parser.signing_counts()
    assert c.acks == 0 and c.accepted == 0 and c.badsig_rejected > 0
    assert parser.stats.messages == 0
    assert problem is not None and "does not match" in problem


def test_forged_timestamp_does_not_lock_the_vehicle_out(vehicle: socket.socket) -> None:
    """A frame on our stream (link 3, system 255, component 1) with another key and timestamp
    2^48-1 reaches the simulated helicopter first; our signed command is still answered."""
    parser, problem = talk(vehicle, KEY, first=forged(sysid=255))
    c = parser.signing_counts()
    assert c.acks >= 1 and problem is None
