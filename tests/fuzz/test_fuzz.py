"""CI's share of the fuzzing: the atheris target's body on hypothesis-made inputs."""

from __future__ import annotations

import binascii
import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from fuzz_decoder import check_one_input, seed_inputs, split_input
from hypothesis import given, settings
from hypothesis import strategies as st
from protocol_strategies import hostile_streams

TARGET = Path(__file__).resolve().parent / "fuzz_decoder.py"


def with_cuts(stream: bytes, cuts: list[int]) -> bytes:
    cuts = cuts[:7]
    return bytes([len(cuts)]) + b"".join(c.to_bytes(2, "little") for c in cuts) + stream


def forged(mid: int, payload: bytes, seq: int = 0) -> bytes:
    body = bytes((mid, seq, len(payload))) + payload
    return b"\xeb\x90" + body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF))


def test_split_input() -> None:
    assert split_input(b"") == (b"", [])
    assert split_input(b"\x02\x05\x00\xff\xff" + b"abc") == (b"abc", [1, 3])


@settings(max_examples=300, deadline=None)
@given(hostile_streams, st.lists(st.integers(0, 65535), max_size=7))
def test_hostile_streams(stream: bytes, cuts: list[int]) -> None:
    check_one_input(with_cuts(stream, cuts))


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=1500))
def test_raw_fuzzer_inputs(data: bytes) -> None:
    check_one_input(data)


def test_forged_payloads_the_encoder_refuses() -> None:
    nan = float("nan")
    stream = b"".join(
        [
            forged(1, struct.pack("<dd14hhhh", nan, 1e300, *range(14), 1, 2, 30000)),
            forged(1, struct.pack("<dd14hhhh", 89.9999, 0.0, *([32767] * 14), 1, 2, 30000)),
            forged(2, struct.pack("<ddfddIBBHBB", 1.0, 2.0, nan, 3.0, 4.0, 5, 6, 7, 8, 9, 10)),
            forged(4, bytes([1, 2, 3, 0xFF]), seq=9),
            forged(3, struct.pack("<I16i", 7, *range(16))),
        ]
    )
    check_one_input(with_cuts(stream, [3, 70]))


def test_seed_inputs_hold_messages() -> None:
    from protocol.capture import decode_capture

    for seed in seed_inputs():
        check_one_input(seed)
        assert decode_capture(split_input(seed)[0])[1].total_messages >= 1


def test_a_broken_target_is_caught() -> None:
    """The checks can fail: a stream whose one message is not in the (altered) input."""
    with pytest.raises(ValueError):
        from fuzz_decoder import _came_from

        from protocol import Ack

        _came_from(os.urandom(8).replace(b"\xeb", b"\x00"), [Ack(1, 2, 0)])


@pytest.mark.skipif(sys.platform != "linux", reason="atheris runs on Linux")
def test_the_fuzzer_runs_from_one_command(tmp_path: Path) -> None:
    pytest.importorskip("atheris")
    run = subprocess.run(
        [sys.executable, str(TARGET), "-runs=300", "-seed=1"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert "Done 300 runs" in run.stderr


# --- the running station and pilot (fuzz_station.py) ---------------------------------------

STATION_TARGET = Path(__file__).resolve().parent / "fuzz_station.py"


def test_station_inputs_split_into_chunks() -> None:
    from fuzz_station import mavlink_frame, split_input

    chunks = split_input(b"\x05\x02ab" + b"\xc1\x04\x00\x02\x01\x07" + b"\x01")
    assert [(c.delay_s, c.link) for c in chunks] == [(0.1, "platform"), (0.02, "vehicle")]
    assert chunks[0].data == b"ab"
    from bridge.station.mavlink_parser import MavlinkParser

    (msg,) = MavlinkParser().feed(mavlink_frame(b"\x00\x02\x01\x07"))  # a valid CRC
    assert msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 2 and msg.custom_mode == 7


@pytest.mark.slow
def test_station_seed_inputs() -> None:
    from fuzz_station import check_one_input, seed_inputs

    for seed in seed_inputs():
        check_one_input(seed)


@pytest.mark.slow
@settings(max_examples=15, deadline=None)
@given(st.binary(max_size=400))
def test_station_raw_fuzzer_inputs(data: bytes) -> None:
    from fuzz_station import check_one_input

    check_one_input(data)


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.skipif(sys.platform != "linux", reason="atheris runs on Linux")
def test_the_station_fuzzer_runs_from_one_command(tmp_path: Path) -> None:
    # Each input flies the demo to its first leg (about a second on an idle core, several
    # under load): 60 inputs keep CI's share bounded; a longer run is the README's command.
    pytest.importorskip("atheris")
    run = subprocess.run(
        [sys.executable, str(STATION_TARGET), "-runs=60", "-seed=1"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=840,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert "Done 60 runs" in run.stderr
