"""decode_capture_columns: the columns hold the streaming decoder's values, field by field."""

from __future__ import annotations

import binascii
import random
import struct
from dataclasses import fields

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from protocol_strategies import MAGIC, decode_all, hostile_streams, messages

from protocol import Ack, Message, Status, Survey, Targets, encode
from protocol.capture import decode_capture, decode_capture_columns
from protocol.capture_columns import ITER_BLOCK, CaptureColumns
from protocol.codec import decode_payload
from protocol.columns import as_lists
from protocol.messages import PAYLOAD_LEN

F8 = np.float64


def bits(values: list[float]) -> list[int]:
    """Each float's exact bits (NaN equal to the same NaN, -0.0 apart from 0.0)."""
    out: list[int] = np.array(values, dtype=F8).view(np.uint64).tolist()
    return out


def column_bits(table: np.ndarray, name: str) -> list[int]:
    out: list[int] = np.ascontiguousarray(table[name], dtype=F8).view(np.uint64).tolist()
    return out


def check_targets(table: np.ndarray, ms: list[Targets]) -> None:
    for j in range(8):
        assert column_bits(table, f"lat{j + 1}_deg") == bits([m.points[j][0] for m in ms])
        assert column_bits(table, f"lon{j + 1}_deg") == bits([m.points[j][1] for m in ms])
    for name in ("v_north_m_s", "v_east_m_s", "heading_deg"):
        assert column_bits(table, name) == bits([getattr(m, name) for m in ms])


def check_statuses(table: np.ndarray, ms: list[Status]) -> None:
    hdop = [np.nan if m.hdop is None else m.hdop for m in ms]
    assert column_bits(table, "hdop") == bits(hdop)
    for f in fields(Status):
        if f.name in ("hdop", "seq"):
            continue
        got = table[f.name].tolist()
        want = [getattr(m, f.name) for m in ms]
        if isinstance(want[0] if want else 0, float):
            assert column_bits(table, f.name) == bits(want), f.name
        else:
            assert got == want, f.name


def check_surveys(table: np.ndarray, ms: list[Survey]) -> None:
    assert table["survey_id"].tolist() == [m.survey_id for m in ms]
    for j in range(8):
        assert column_bits(table, f"forward{j + 1}_m") == bits([m.offsets[j][0] for m in ms])
        assert column_bits(table, f"right{j + 1}_m") == bits([m.offsets[j][1] for m in ms])


def check_acks(table: np.ndarray, ms: list[Ack]) -> None:
    for name in ("acked_msg_id", "acked_seq", "result"):
        assert table[name].tolist() == [getattr(m, name) for m in ms]


def check_offsets(data: bytes, cols: CaptureColumns, want: list[Message]) -> None:
    """Each row's offset is its message's magic: the bytes there decode to that message."""
    by_index: dict[int, int] = {}
    for table in cols.tables().values():
        by_index.update(zip(table["index"].tolist(), table["offset"].tolist(), strict=True))
    assert sorted(by_index) == list(range(len(want)))
    offsets = [by_index[k] for k in range(len(want))]
    assert offsets == sorted(offsets)
    for off, m in zip(offsets, want, strict=True):
        assert data[off : off + 2] == MAGIC
        assert (data[off + 2], data[off + 3], data[off + 4]) == (
            m.msg_id,
            m.seq,
            PAYLOAD_LEN[m.msg_id],
        )
        payload = data[off + 5 : off + 5 + PAYLOAD_LEN[m.msg_id]]
        assert repr(decode_payload(m.msg_id, payload, m.seq)) == repr(m)


def check(data: bytes) -> CaptureColumns:
    want, decoder = decode_all(data, list(range(1000, len(data), 1000)))
    cols = decode_capture_columns(data)
    assert cols.stats == decoder.stats
    assert len(cols) == len(want)
    kinds = [(cols.targets, Targets, check_targets), (cols.statuses, Status, check_statuses)]
    kinds += [(cols.surveys, Survey, check_surveys), (cols.acks, Ack, check_acks)]
    for table, cls, checker in kinds:
        mine = [k for k, m in enumerate(want) if isinstance(m, cls)]
        assert table["index"].tolist() == mine
        assert table["seq"].tolist() == [want[k].seq for k in mine]
        checker(table, [want[k] for k in mine])  # type: ignore[operator]
    check_offsets(data, cols, want)
    got = cols.messages()
    assert repr(got) == repr(want)  # repr: exact floats, and NaN equal to NaN
    assert [type(m) for m in got] == [type(m) for m in want]
    return cols


@settings(max_examples=300)
@given(hostile_streams)
def test_hostile_streams(data: bytes) -> None:
    check(data)


@given(st.lists(messages, max_size=30), st.randoms(use_true_random=False))
def test_mixed_types_in_order(ms: list[Message], rnd: random.Random) -> None:
    data = b"".join(encode(m, rnd.randrange(256)) + MAGIC[: rnd.randrange(3)] for m in ms)
    cols = check(data)
    assert [m.name for m in cols] == [m.name for m in ms]


def frame(mid: int, payload: bytes, seq: int = 1) -> bytes:
    body = bytes((mid, seq, len(payload))) + payload
    return MAGIC + body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF))


def targets_payload(lat1: float, lon1: float, vn: int, ve: int, hd: int, d: int = -1) -> bytes:
    return struct.pack("<dd14hhhh", lat1, lon1, *([d] * 14), vn, ve, hd)


def status_payload(alt: float = 0.1, tow: int = 5, fix: int = 6) -> bytes:
    return struct.pack("<ddfddIBBHBB", 1, 2, alt, 3, 4, tow, fix, 17, 0xFFFE, 255, 9)


def test_values_at_the_edges_are_kept_and_past_them_refused() -> None:
    kept = [
        frame(1, targets_payload(-0.0, 0.0, 0, 0, -18000)),
        frame(1, targets_payload(89.9, 179.9, 5000, 0, 17999)),  # 50 m/s, on the limit
        frame(1, targets_payload(90.0, -180.0, 3000, -4000, 0, d=0)),  # the corner itself
        frame(2, status_payload(alt=-500.0, tow=604_799_999, fix=8)),
        frame(2, status_payload(alt=10_000.0)),
        frame(4, bytes([1, 2, 2, 0xFF])),
        frame(3, struct.pack("<I16i", 7, 1_000_000, 0, *([-600_000, 800_000] * 7))),
    ]
    refused = [
        frame(1, targets_payload(-0.0, 0.0, 0, 0, -18001)),
        frame(1, targets_payload(0.0, 0.0, 0, 0, 18000)),
        frame(1, targets_payload(10.0, 10.0, 3000, 4001, 0)),
        frame(1, targets_payload(90.0, 0.0, 0, 0, 0, d=1)),  # point 2 past the pole
        frame(1, targets_payload(0.0, -180.0, 0, 0, 0, d=-1)),
        frame(2, status_payload(alt=-500.1)),
        frame(2, status_payload(tow=604_800_000)),
        frame(2, status_payload(fix=9)),
        frame(4, bytes([1, 2, 3, 0])),
        frame(3, struct.pack("<I16i", 7, *([0] * 15), 1_000_001)),
    ]
    cols = check(b"".join(kept + refused))
    assert len(cols) == len(kept) and cols.stats.invalid_values == len(refused)
    assert cols.targets["heading_deg"].tolist() == [-180.0, 179.99, 0.0]  # as on the wire
    assert cols.statuses["hdop"].tolist() == [655.34, 655.34]
    assert cols.statuses["gps_tow_ms"].tolist() == [604_799_999, 5]
    assert cols.surveys["forward1_m"].tolist() == [1000.0]
    assert [line.split(": ", 1)[1] for line in cols.invalid] == [
        "heading_deg is -180.01 (outside [-180, 180))",
        "heading_deg is 180.0 (outside [-180, 180))",
        "speed is 50.01 (over 50 m/s)",
        "points[2].lat is 90.0000001 (outside [-90, 90])",
        "points[2].lon is -180.0000001 (outside [-180, 180])",
        "antenna_alt_m is -500.1000061035156 (outside [-500, 10000])",
        "gps_tow_ms is 604800000 (a week is 604800000 ms)",
        "fix_type is 9 (outside [0, 8])",
        "result is 3 (outside [0, 2])",
        "offsets[8] is 1000.001 (reach over 1000 m)",
    ]


def test_a_long_noisy_capture_and_the_sequence() -> None:
    rnd = random.Random(5)
    pts = tuple((32.0355 + k * 1e-5, 118.8145 - k * 1e-5) for k in range(8))
    pool: list[Message] = [
        Targets(pts, 1.5, -0.25, 90.0),
        Status(32.0, 118.0, 12.5, 32.1, 118.1, 1234, 6, 17, None, 3, 4),
        Survey(4, tuple((k * 1.0, -k * 0.5) for k in range(8))),
        Ack(3, 2, 0),
    ]
    parts = []
    for k in range(ITER_BLOCK + 3000):
        f = bytearray(encode(rnd.choice(pool), k & 0xFF))
        if rnd.random() < 0.05:
            f[rnd.randrange(len(f))] ^= 1 << rnd.randrange(8)
        parts.append(bytes(f) + rnd.randbytes(rnd.randrange(4)))
    data = b"".join(parts)
    cols = check(data)
    want, stats = decode_capture(data)
    assert stats == cols.stats and len(want) > ITER_BLOCK
    assert repr(list(cols)) == repr(want)  # iterated a block at a time
    assert repr(cols[ITER_BLOCK - 2 : ITER_BLOCK + 2]) == repr(
        want[ITER_BLOCK - 2 : ITER_BLOCK + 2]
    )
    assert repr(cols[::997]) == repr(want[::997])
    assert repr(cols[-1]) == repr(want[-1]) and repr(cols[0]) == repr(want[0])
    assert repr(cols.messages(10, 20)) == repr(want[10:20])
    assert cols.messages(20, 10) == [] and cols.messages(len(want), len(want) + 5) == []
    with pytest.raises(IndexError):
        cols[len(want)]
    assert decode_capture_columns(memoryview(data)).stats == stats
    assert decode_capture_columns(bytearray(data)).stats == stats


def test_empty_and_junk() -> None:
    for data in [b"", b"\xeb", MAGIC, MAGIC + b"\x01\x00\x32" + bytes(20), bytes(range(256))]:
        cols = check(data)
        assert len(cols) == 0 and list(cols) == [] and cols.messages() == []
        for table in cols.tables().values():
            assert table.size == 0 and "index" in (table.dtype.names or ())


def test_table_columns_are_the_storage_names() -> None:
    cols = decode_capture_columns(b"")
    points = [f"{ax}{k}_deg" for k in range(1, 9) for ax in ("lat", "lon")]
    assert cols.targets.dtype.names == (
        "index", "offset", *points, "v_north_m_s", "v_east_m_s", "heading_deg", "seq"
    )  # fmt: skip
    status = {f.name for f in fields(Status)}
    assert set(cols.statuses.dtype.names or ()) == status | {"index", "offset"}
    assert set(cols.acks.dtype.names or ()) == {f.name for f in fields(Ack)} | {"index", "offset"}
    offsets = [f"{ax}{k}_m" for k in range(1, 9) for ax in ("forward", "right")]
    assert cols.surveys.dtype.names == ("index", "offset", *offsets, "survey_id", "seq")


def test_as_lists_gives_python_values_for_rows() -> None:
    data = encode(Status(1.0, 2.0, 3.5, 4.0, 5.0, 6, 3, 9, None, 1, 2), 7)
    data += encode(Status(1.0, 2.0, 3.5, 4.0, 5.0, 6, 3, 9, 1.25, 1, 2), 8)
    cols = decode_capture_columns(data)
    lists = as_lists(cols.statuses)
    assert lists["hdop"] == [None, 1.25]
    assert lists["seq"] == [7, 8] and lists["index"] == [0, 1] and lists["offset"] == [0, 53]
    assert all(type(v) is int for v in lists["gps_tow_ms"] + lists["fix_type"])
    assert type(lists["antenna_alt_m"][0]) is float
    assert as_lists(cols.targets) == {name: [] for name in cols.targets.dtype.names or ()}
    assert cols == cols and cols != decode_capture_columns(data)  # compared by identity
