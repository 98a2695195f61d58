"""The streaming receiver against every rule of the spec's "Receiving" section."""

from __future__ import annotations

import binascii
import itertools
import random

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from protocol_strategies import (
    MAGIC,
    cuts_for,
    decode_all,
    flip_bit,
    frames,
    hostile_streams,
    messages,
    quiet_noise,
    seqs,
    stray_magics,
    total_wire,
)

import protocol.decoder as decoder_module
from protocol import Ack, Decoder, Message, Survey, encode
from protocol.codec import CRC, wire_size
from protocol.crc import CRC16, crc16_ccitt_false
from protocol.crc_numpy import crc16_rows, crc_after_byte


def test_crc_check_value() -> None:
    assert crc16_ccitt_false(b"123456789") == 0x29B1


def test_crc_stored_little_endian() -> None:
    frame = encode(Ack(3, 2, 0), 7)
    assert CRC.unpack(frame[-2:])[0] == crc16_ccitt_false(frame[2:-2])


@given(hostile_streams, st.data())
def test_output_does_not_depend_on_the_cuts(data: bytes, draw: st.DataObject) -> None:
    whole, ref = decode_all(data)
    bytewise, d1 = decode_all(data, list(range(1, len(data))))
    chunked, d2 = decode_all(data, draw.draw(cuts_for(data)))
    assert repr(bytewise) == repr(whole) == repr(chunked)
    assert d1.stats == ref.stats == d2.stats
    assert ref.stats.bytes_in == len(data)
    assert ref.stats.bytes_discarded + total_wire(whole) == len(data)


@given(st.binary(max_size=2000), st.data())
def test_random_bytes_never_raise(data: bytes, draw: st.DataObject) -> None:
    out, decoder = decode_all(data, draw.draw(cuts_for(data)))
    for m in out:  # by astronomically small chance a message; then it came from the input
        assert encode(m, m.seq) in data
    assert decoder.stats.bytes_discarded + total_wire(out) == len(data)


@given(st.binary(max_size=2000).map(lambda b: b.replace(b"\xeb", b"\x00")))
def test_bytes_without_a_magic_yield_nothing(data: bytes) -> None:
    out, decoder = decode_all(data)
    assert out == []
    assert decoder.stats.bytes_discarded == len(data)
    assert decoder.stats.bad_headers == decoder.stats.crc_errors == decoder.stats.truncated == 0


@given(messages, seqs, messages, st.data())
def test_one_flipped_bit_rejects_the_message_only(
    m: Message, seq: int, after: Message, draw: st.DataObject
) -> None:
    frame = encode(m, seq)
    bit = draw.draw(st.integers(0, 8 * len(frame) - 1))
    intact = encode(after, (seq + 1) & 0xFF)
    out, decoder = decode_all(flip_bit(frame, bit) + intact)
    assert [encode(x, x.seq) for x in out] == [intact]
    s = decoder.stats
    if bit >= 16:  # the magic survived: this candidate is rejected, by its header or CRC
        assert s.bad_headers + s.crc_errors >= 1
    assert s.bytes_discarded == len(frame)


@given(st.lists(frames(), min_size=1, max_size=8), st.data())
def test_noise_and_stray_magics_lose_no_message(fs: list[bytes], draw: st.DataObject) -> None:
    junk = st.lists(st.one_of(quiet_noise, stray_magics()), max_size=3).map(b"".join)
    data = b"".join(draw.draw(junk) + f for f in fs) + draw.draw(junk)
    out, _ = decode_all(data, draw.draw(cuts_for(data)))
    assert [encode(m, m.seq) for m in out] == fs


@given(st.lists(seqs, min_size=1, max_size=40))
def test_seq_gaps(seq_list: list[int]) -> None:
    data = b"".join(encode(Ack(1, 2, 0), s) for s in seq_list)
    out, decoder = decode_all(data)
    assert [m.seq for m in out] == seq_list
    want = sum((b - a - 1) % 256 for a, b in itertools.pairwise(seq_list))
    assert decoder.stats.seq_gaps == want


def test_seq_gaps_across_the_wrap() -> None:
    for seq_list, gaps in [([254, 255, 0, 1], 0), ([255, 1], 1), ([250, 3], 8), ([7, 7], 255)]:
        _, decoder = decode_all(b"".join(encode(Ack(1, 2, 0), s) for s in seq_list))
        assert decoder.stats.seq_gaps == gaps, seq_list


def test_seq_gaps_span_feeds() -> None:
    d = Decoder()
    d.feed(encode(Ack(1, 2, 0), 255))
    d.feed(encode(Ack(1, 2, 0), 2))
    assert d.stats.seq_gaps == 2


def test_bad_header_is_rejected_without_waiting() -> None:
    d = Decoder()
    assert d.feed(MAGIC + b"\x09") == []
    assert d.stats.bad_headers == 1 and d.pending == 0 and d.stats.bytes_discarded == 3
    d = Decoder()
    d.feed(MAGIC + b"\x01\x05\xff")  # TARGETS with len 255: never waited for
    assert d.stats.bad_headers == 1 and d.pending == 0


def test_incomplete_message_waits_then_completes() -> None:
    frame = encode(Ack(3, 2, 0), 9)
    d = Decoder()
    assert d.feed(frame[:-1]) == []
    assert d.pending == len(frame) - 1 and d.stats.bytes_discarded == 0
    assert d.feed(frame[-1:]) == [Ack(3, 2, 0, 9)]
    assert d.pending == 0


def test_truncated_at_the_end_and_the_search_goes_on() -> None:
    inner = encode(Ack(1, 1, 0), 4)
    survey = Survey(1, tuple((0.0, 0.0) for _ in range(8)))
    header = encode(survey, 9)[:5]  # the header passes; the other 70 bytes never come
    d = Decoder()
    assert d.feed(header + inner) == []  # waiting: the inner frame is inside the claimed span
    assert d.stats.truncated == 0 and d.pending == 5 + len(inner)
    assert d.finish() == [Ack(1, 1, 0, 4)]
    assert d.stats.truncated == 1 and d.stats.bytes_discarded == 5


def test_magic_alone_at_the_end_is_truncated() -> None:
    for tail, truncated in [
        (MAGIC, 1),
        (MAGIC + b"\x01", 1),
        (MAGIC + b"\x01\x00", 1),
        (b"\xeb", 0),
    ]:
        _, d = decode_all(encode(Ack(1, 1, 0), 0) + tail)
        assert d.stats.truncated == truncated and d.stats.bytes_discarded == len(tail), tail


def test_crc_error_resumes_after_the_magic() -> None:
    inner = encode(Ack(1, 1, 0), 4)
    outer = bytearray(encode(Ack(3, 2, 0), 9))
    outer[-1] ^= 0xFF
    data = bytes(outer[:5]) + inner + bytes(outer[5:])  # a real message inside a corrupt one
    out, d = decode_all(data)
    assert out == [Ack(1, 1, 0, 4)]
    assert d.stats.crc_errors == 1
    assert d.stats.bytes_discarded == len(outer)


def test_counts_by_type_and_large_random_cuts() -> None:
    rnd = random.Random(5)
    ms = [Ack(1, k % 256, 0) for k in range(500)]
    data = b"".join(encode(m, k % 256) + bytes(rnd.randrange(3)) for k, m in enumerate(ms))
    cuts = sorted(rnd.sample(range(len(data)), 300))
    out, d = decode_all(data, cuts)
    assert len(out) == 500 and d.stats.messages["ACK"] == 500
    assert d.stats.total_messages == 500
    assert d.stats.as_dict()["messages"] == {"TARGETS": 0, "STATUS": 0, "SURVEY": 0, "ACK": 500}
    assert d.stats.bytes_discarded == len(data) - 500 * wire_size(4)


@given(hostile_streams, st.data())
def test_bulk_path_equals_the_byte_loop(data: bytes, draw: st.DataObject) -> None:
    """Feeds of BULK_AT bytes or more go through the column-wise pass: the same results."""
    cuts = draw.draw(cuts_for(data))
    plain, d_plain = decode_all(data, cuts)
    bulk, d_bulk = decode_all(data, cuts, Decoder(bulk_at=0))  # every feed in bulk
    assert repr(bulk) == repr(plain)
    assert d_bulk.stats == d_plain.stats


def test_bulk_and_byte_loop_alternate_on_one_link() -> None:
    rnd = random.Random(3)
    frames = [encode(Ack(1, k % 256, 0), k % 256) + bytes(rnd.randrange(4)) for k in range(9000)]
    data = b"".join(frames) + MAGIC + b"\x01"
    sizes = [40_000, 7, 1_000, 33_000, 1, 64, 35_000]  # above and below BULK_AT, in turn
    cuts = list(itertools.accumulate(sizes))
    assert cuts[-1] < len(data) and min(sizes) < decoder_module.BULK_AT < max(sizes)
    out, d = decode_all(data, cuts)
    assert len(out) == 9000 and d.stats.truncated == 1
    assert d.stats.bytes_discarded == len(data) - 9000 * wire_size(4)
    assert repr(out) == repr(decode_all(data, list(range(0, len(data), 500)))[0])


@given(st.binary(max_size=300))
def test_crc_implementations_agree(data: bytes) -> None:
    assert CRC16(data) == binascii.crc_hqx(data, 0xFFFF) == crc16_ccitt_false(data)


@given(st.integers(1, 40), st.integers(0, 60), st.integers(0, 255), st.randoms())
def test_column_wise_crc(half: int, rows: int, first: int, rnd: random.Random) -> None:
    table = np.frombuffer(rnd.randbytes(rows * 2 * half), np.uint8).reshape(rows, 2 * half)
    got = crc16_rows(table, crc_after_byte(0xFFFF, first)).tolist()
    assert got == [binascii.crc_hqx(bytes([first]) + row.tobytes(), 0xFFFF) for row in table]
