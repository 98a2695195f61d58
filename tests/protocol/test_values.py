"""The receiver's value rules: a CRC-valid message with a value no platform sends is refused,
counted, described, and its seq still counted as received."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st
from protocol_strategies import decode_all, forge, forged_frames, messages, seqs

from protocol import Ack, Decoder, Message, Status, Survey, Targets, encode
from protocol.codec import decode_payload, wire_size
from protocol.messages import INVALID_KEPT, MAX_PLATFORM_SPEED_M_S, WEEK_MS, check

NAN, INF = float("nan"), float("inf")
PTS = tuple((32.0355 + k * 1e-5, 118.8145 - k * 1e-5) for k in range(8))
STATUS = Status(32.0355, 118.8145, 12.5, 32.0361, 118.8139, 123456, 6, 17, 0.9, 3, 4)
GOOD = Targets(PTS, 1.5, -0.25, 90.0)


def targets(
    lat1: float = 32.0,
    lon1: float = 118.0,
    vn: int = 150,
    ve: int = -25,
    hd: int = 9000,
    d: int = 100,
) -> bytes:
    """A TARGETS payload with any lat1, lon1, raw velocity, heading and deltas (1e-7 deg)."""
    return struct.pack("<dd14hhhh", lat1, lon1, *([d] * 14), vn, ve, hd)


def status(**fields: float) -> bytes:
    """STATUS's payload with some fields replaced (wire layout, any values)."""
    values = {
        "alat": 32.0,
        "alon": 118.0,
        "alt": 12.5,
        "tlat": 32.0,
        "tlon": 118.0,
        "tow": 1234,
        "fix": 6,
    }
    values.update(fields)
    v = values
    return struct.pack(
        "<ddfddIBBHBB",
        v["alat"],
        v["alon"],
        v["alt"],
        v["tlat"],
        v["tlon"],
        int(v["tow"]),
        int(v["fix"]),
        17,
        90,
        3,
        4,
    )


def survey(forward_mm: int, right_mm: int = 0) -> bytes:
    return struct.pack("<I16i", 7, *([1000, -500] * 7), forward_mm, right_mm)


def refused(mid: int, payload: bytes) -> str:
    """Feed one forged frame between two good ones; assert it is refused; its description."""
    d = Decoder()
    data = encode(Ack(1, 1, 0), 4) + forge(mid, payload, seq=5) + encode(Ack(1, 1, 0), 6)
    out = d.feed(data) + d.finish()
    assert out == [Ack(1, 1, 0, 4), Ack(1, 1, 0, 6)]
    s = d.stats
    assert s.invalid_values == 1 and sum(s.invalid.values()) == 1
    assert s.seq_gaps == 0  # seq 5 was received, refused, not lost
    assert s.bytes_discarded == wire_size(mid)
    assert s.messages["ACK"] == 2 and s.total_messages == 2
    (note,) = d.take_invalid()
    assert d.take_invalid() == []
    assert "\n" not in note
    return note


def kept(mid: int, payload: bytes) -> Message:
    out, d = decode_all(forge(mid, payload, 3))
    assert len(out) == 1 and d.stats.invalid_values == 0, d.take_invalid()
    return out[0]


@pytest.mark.parametrize(
    ("payload", "field"),
    [
        (targets(lat1=INF), "points[1].lat is inf (not finite)"),
        (targets(lat1=-INF), "points[1].lat is -inf"),
        (targets(lat1=NAN), "points[1].lat is nan"),
        (targets(lon1=NAN), "points[1].lon is nan"),
        (targets(lat1=90.5), "points[1].lat is 90.5 (outside [-90, 90])"),
        (targets(lat1=-1e300), "points[1].lat is -1e+300"),
        (targets(lon1=180.25), "points[1].lon is 180.25 (outside [-180, 180])"),
        (targets(lat1=89.9995, d=10_000), "points[2].lat is 90.000"),  # point 1 in, 2 past
        (targets(lon1=-179.9999, d=-2_000), "points[2].lon is -180.000"),
        (targets(hd=18000), "heading_deg is 180.0 (outside [-180, 180))"),
        (targets(hd=-18001), "heading_deg is -180.01"),
        (targets(hd=32767), "heading_deg is 327.67"),
        (targets(hd=-32768), "heading_deg is -327.68"),
        (targets(vn=5001, ve=0), "speed is 50.01 (over 50 m/s)"),
        (targets(vn=-3000, ve=4001), "speed is 50.01"),
        (targets(vn=-32768, ve=-32768), "speed is 463.41"),
    ],
)
def test_targets_refused(payload: bytes, field: str) -> None:
    note = refused(1, payload)
    assert note.startswith("TARGETS seq 5: ") and field in note, note


@pytest.mark.parametrize(
    "payload",
    [
        targets(lat1=89.998, hd=17999),
        targets(lat1=-90.0, lon1=-180.0),
        targets(lat1=-0.0, hd=-18000),
        targets(vn=5000, ve=0),
        targets(vn=3000, ve=-4000),
        targets(vn=-1400, ve=4800),
    ],
)
def test_targets_at_the_edges_kept(payload: bytes) -> None:
    m = kept(1, payload)
    assert isinstance(m, Targets) and -180.0 <= m.heading_deg < 180.0
    assert m.v_north_m_s**2 + m.v_east_m_s**2 <= MAX_PLATFORM_SPEED_M_S**2


@pytest.mark.parametrize(
    ("payload", "field"),
    [
        (status(alat=NAN), "antenna.lat is nan (not finite)"),
        (status(alon=-INF), "antenna.lon is -inf"),
        (status(alat=90.01), "antenna.lat is 90.01"),
        (status(alt=NAN), "antenna_alt_m is nan (not finite)"),
        (status(alt=INF), "antenna_alt_m is inf"),
        (status(alt=-600.0), "antenna_alt_m is -600.0 (outside [-500, 10000])"),
        (status(alt=10_001.0), "antenna_alt_m is 10001.0"),
        (status(tlat=-91.0), "takeoff.lat is -91.0"),
        (status(tlon=NAN), "takeoff.lon is nan"),
        (status(fix=9), "fix_type is 9 (outside [0, 8])"),
        (status(fix=255), "fix_type is 255"),
        (status(tow=WEEK_MS), f"gps_tow_ms is {WEEK_MS}"),
        (status(tow=2**32 - 1), "gps_tow_ms is 4294967295"),
    ],
)
def test_status_refused(payload: bytes, field: str) -> None:
    note = refused(2, payload)
    assert note.startswith("STATUS seq 5: ") and field in note, note


def test_status_at_the_edges_kept() -> None:
    m = kept(2, status(alt=-500.0, fix=8, tow=WEEK_MS - 1, alat=-90.0, tlon=180.0))
    assert isinstance(m, Status) and (m.fix_type, m.gps_tow_ms) == (8, WEEK_MS - 1)
    assert isinstance(kept(2, status(alt=10_000.0)), Status)


def test_ack_result_refused_past_2() -> None:
    for result in (3, 4, 255):
        assert (
            refused(4, bytes([3, 2, result, 0]))
            == f"ACK seq 5: result is {result} (outside [0, 2])"
        )
    assert kept(4, bytes([3, 2, 2, 0])) == Ack(3, 2, 2, 3)


def test_survey_reach_refused_past_1_km() -> None:
    assert (
        refused(3, survey(1_000_001)) == "SURVEY seq 5: offsets[8] is 1000.001 (reach over 1000 m)"
    )
    assert "offsets[8] is 1000.0" in refused(3, survey(800_000, 600_001))
    assert "offsets[8]" in refused(3, survey(-(2**31), -(2**31)))
    m = kept(3, survey(600_000, -800_000))
    assert isinstance(m, Survey) and m.offsets[7] == (600.0, -800.0)


def test_descriptions_are_bounded_and_counts_are_not() -> None:
    d = Decoder()
    bad = b"".join(forge(1, targets(lat1=NAN), k & 0xFF) for k in range(INVALID_KEPT + 10))
    assert d.feed(bad) == []
    notes = d.take_invalid()
    assert len(notes) == INVALID_KEPT and notes[-1].startswith(f"TARGETS seq {INVALID_KEPT + 9}:")
    assert d.stats.invalid["TARGETS"] == INVALID_KEPT + 10 and d.stats.seq_gaps == 0


def test_the_bulk_path_refuses_the_same() -> None:
    data = b"".join(encode(GOOD, k) if k % 3 else forge(1, targets(lat1=INF), k) for k in range(30))
    small, d_small = decode_all(data, list(range(57, len(data), 57)))
    bulk, d_bulk = decode_all(data, [], Decoder(bulk_at=0))
    assert repr(bulk) == repr(small) and len(bulk) == 20
    assert d_bulk.stats == d_small.stats and d_bulk.stats.invalid_values == 10
    assert d_bulk.take_invalid() == d_small.take_invalid()


def test_the_stats_summary_counts_them() -> None:
    _, d = decode_all(forge(2, status(alt=NAN)) + forge(1, targets(hd=20000)))
    summary = d.stats.as_dict()
    assert summary["invalid_values"] == 2
    assert summary["invalid"] == {"TARGETS": 1, "STATUS": 1, "SURVEY": 0, "ACK": 0}


@given(forged_frames)
def test_a_forged_frame_is_yielded_exactly_when_its_values_pass(frame: bytes) -> None:
    out, d = decode_all(frame)
    m = decode_payload(frame[2], frame[5:-2], frame[3])
    wrong = check(m)
    if wrong is None:
        assert repr(out) == repr([m]) and d.stats.invalid_values == 0
    else:
        assert out == [] and d.stats.invalid_values == 1
        assert d.take_invalid() == [wrong.describe(m)]
        assert d.stats.bytes_discarded == len(frame)


@given(messages, seqs)
def test_what_the_encoder_writes_from_sane_values_is_taken(m: Message, seq: int) -> None:
    out, d = decode_all(encode(m, seq))
    assert len(out) == 1 and d.stats.invalid_values == 0


@given(st.sampled_from([NAN, INF, -INF]), st.integers(1, 8), st.booleans())
def test_the_encoder_refuses_non_finite_points(value: float, k: int, lat: bool) -> None:
    from protocol import EncodeError

    pts = list(PTS)
    pts[k - 1] = (value, PTS[k - 1][1]) if lat else (PTS[k - 1][0], value)
    with pytest.raises(EncodeError, match="not finite"):
        encode(Targets(tuple(pts), 0.0, 0.0, 0.0), 0)
