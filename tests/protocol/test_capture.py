"""The whole-capture decoder gives exactly what the streaming receiver gives, on any input."""

from __future__ import annotations

import binascii
import random
import struct

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from protocol_strategies import MAGIC, decode_all, flip_bit, hostile_streams, messages

from protocol import Ack, DecoderStats, Message, Status, Survey, Targets, encode
from protocol.capture import decode_capture, find_magics


def same(data: bytes) -> tuple[list[Message], DecoderStats]:
    # Feeds under BULK_AT, so that the reference is the streaming decoder's byte loop.
    want, decoder = decode_all(data, list(range(1000, len(data), 1000)))
    got, stats = decode_capture(data)
    assert repr(got) == repr(want)  # repr: exact floats, and NaN equal to NaN
    assert [type(m) for m in got] == [type(m) for m in want]
    assert stats == decoder.stats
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


def test_payload_values_the_encoder_would_refuse() -> None:
    """CRC-valid payloads with NaN, huge latitudes, headings off the scale, a reserved byte."""

    def frame(mid: int, payload: bytes, seq: int = 1) -> bytes:
        body = bytes((mid, seq, len(payload))) + payload
        return MAGIC + body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF))

    nan = float("nan")
    bad_targets = struct.pack("<dd14hhhh", nan, 1e300, *range(14), -32768, 32767, 30000)
    bad_status = struct.pack(
        "<ddfddIBBHBB", nan, -nan, float("inf"), 91.0, 0.0, 7, 9, 9, 0xFFFF, 0, 0
    )
    bad_ack = bytes([1, 2, 3, 0xFF])
    bad_survey = struct.pack("<I16i", 0xFFFFFFFF, *([-(2**31)] * 16))
    data = frame(1, bad_targets) + frame(2, bad_status) + frame(4, bad_ack) + frame(3, bad_survey)
    got, _ = same(data)
    assert [m.name for m in got] == ["TARGETS", "STATUS", "ACK", "SURVEY"]
    t = got[0]
    assert isinstance(t, Targets) and t.heading_deg == -60.0  # 300 deg wrapped
    assert isinstance(got[1], Status) and got[1].hdop is None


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
