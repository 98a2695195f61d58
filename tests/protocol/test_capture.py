"""The whole-capture decoder gives exactly what the streaming receiver gives, on any input."""

from __future__ import annotations

import random
import struct

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from protocol_strategies import MAGIC, decode_all, flip_bit, forge, hostile_streams, messages

from protocol import Ack, DecoderStats, Message, Status, Survey, Targets, encode
from protocol.capture import decode_capture, decode_capture_columns, find_magics


def same(data: bytes) -> tuple[list[Message], DecoderStats]:
    # Feeds under BULK_AT, so that the reference is the streaming decoder's byte loop.
    want, decoder = decode_all(data, list(range(1000, len(data), 1000)))
    got, stats = decode_capture(data)
    assert repr(got) == repr(want)  # repr: exact floats, and NaN equal to NaN
    assert [type(m) for m in got] == [type(m) for m in want]
    assert stats == decoder.stats
    assert list(decode_capture_columns(data).invalid) == decoder.take_invalid()
    return got, stats


@settings(max_examples=300)
@given(hostile_streams)
def test_hostile_streams(data: bytes) -> None:
    same(data)


@given(st.binary(max_size=3000))
def test_random_bytes(data: bytes) -> None:
    same(data)


@given(st.lists(messages, max_size=30), st.randoms(use_true_random=False))
def test_mixed_types_keep_their_order(ms: list[Message], rnd: random.Random) -> None:
    data = b"".join(encode(m, rnd.randrange(256)) + MAGIC[: rnd.randrange(3)] for m in ms)
    got, _ = same(data)
    assert [m.name for m in got] == [m.name for m in ms]


def test_edges() -> None:
    ack = encode(Ack(1, 2, 0), 3)
    for data in [
        b"",
        b"\xeb",
        MAGIC,
        MAGIC + b"\x01",
        MAGIC + b"\x09",
        MAGIC + b"\x01\x00",
        MAGIC + b"\x01\x00\x32",
        MAGIC * 3 + b"\x01",
        ack + ack[:-1],
        ack[:4] + ack,
        ack[:5] + ack,
        bytes(ack[:2] + ack),
        flip_bit(ack, 20) + ack,
    ]:
        same(data)


def test_payload_values_the_receiver_refuses() -> None:
    """CRC-valid payloads with NaN, huge latitudes, a heading off the scale, a result of 3:
    neither decoder yields them; both count and describe them alike."""
    nan = float("nan")
    bad_targets = struct.pack("<dd14hhhh", nan, 1e300, *range(14), -32768, 32767, 30000)
    bad_status = struct.pack(
        "<ddfddIBBHBB", nan, -nan, float("inf"), 91.0, 0.0, 7, 9, 9, 0xFFFF, 0, 0
    )
    bad_ack = bytes([1, 2, 3, 0xFF])
    bad_survey = struct.pack("<I16i", 0xFFFFFFFF, *([-(2**31)] * 16))
    ok = encode(Ack(1, 2, 0), 5)
    data = forge(1, bad_targets, 1) + forge(2, bad_status, 2) + forge(4, bad_ack, 3)
    data += forge(3, bad_survey, 4) + ok
    got, stats = same(data)
    assert got == [Ack(1, 2, 0, 5)]
    assert stats.invalid == {"TARGETS": 1, "STATUS": 1, "SURVEY": 1, "ACK": 1}
    assert stats.invalid_values == 4 and stats.seq_gaps == 0
    assert stats.bytes_discarded == len(data) - len(ok)
    notes = decode_capture_columns(data).invalid
    assert notes == (
        "TARGETS seq 1: points[1].lat is nan (not finite)",
        "STATUS seq 2: antenna.lat is nan (not finite)",
        "ACK seq 3: result is 3 (outside [0, 2])",
        "SURVEY seq 4: offsets[1] is 3037000.5 (reach over 1000 m)",
    )


def test_refused_rows_leave_the_tables_and_the_index_closes_up() -> None:
    pts = tuple((32.0355 + k * 1e-5, 118.8145 - k * 1e-5) for k in range(8))
    good = [encode(Targets(pts, 1.5, -0.25, 90.0), k) for k in range(4)]
    bad = forge(1, struct.pack("<d", float("nan")) + good[0][13:-2], 9)  # lat1 NaN
    data = good[0] + bad + good[1] + encode(Ack(1, 1, 0), 7) + bad + good[2]
    cols = decode_capture_columns(data)
    assert len(cols) == 4 and cols.stats.invalid["TARGETS"] == 2
    assert cols.targets["index"].tolist() == [0, 1, 3] and cols.acks["index"].tolist() == [2]
    assert [m.seq for m in cols] == [0, 1, 7, 2]
    same(data)


def test_a_long_noisy_capture() -> None:
    rnd = random.Random(11)
    pts = tuple((32.0355 + k * 1e-5, 118.8145 - k * 1e-5) for k in range(8))
    pool: list[Message] = [
        Targets(pts, 1.5, -0.25, 90.0),
        Status(32.0, 118.0, 12.5, 32.1, 118.1, 1234, 6, 17, 0.9, 3, 4),
        Survey(4, tuple((k * 1.0, -k * 0.5) for k in range(8))),
        Ack(3, 2, 0),
    ]
    parts = []
    for k in range(4000):
        f = bytearray(encode(rnd.choice(pool), k & 0xFF))
        r = rnd.random()
        if r < 0.05:
            f[rnd.randrange(len(f))] ^= 1 << rnd.randrange(8)
        elif r < 0.08:
            f = f[: rnd.randrange(len(f))]
        elif r < 0.12:
            f += rnd.randbytes(rnd.randrange(20))
        parts.append(bytes(f))
    data = b"".join(parts)
    _, stats = same(data)
    assert stats.total_messages > 3500
    assert decode_capture(bytearray(data))[1] == stats
    assert decode_capture(memoryview(data))[1] == stats


def test_find_magics_even_and_odd() -> None:
    data = b"\x00\xeb\x90\xeb\x90\x00\xeb\x90\xeb"
    assert find_magics(np.frombuffer(data, "u1")).tolist() == [1, 3, 6]
