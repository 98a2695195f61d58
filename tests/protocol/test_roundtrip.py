"""Every message survives encode -> decode within its field's quantisation, and re-encodes
to the very same bytes; the fast builders give what the classes' own constructors give."""

from __future__ import annotations

import dataclasses
import math

from hypothesis import given
from hypothesis import strategies as st
from protocol_strategies import (
    acks,
    angle_close,
    close,
    decode_all,
    messages,
    seqs,
    statuses,
    surveys,
    targets,
)

from protocol import Ack, Message, Status, Survey, Targets, encode
from protocol.codec import decode_payload, wire_size
from protocol.messages import build_many, new_ack, new_status, new_survey, new_targets


def one(frame: bytes) -> Message:
    out, decoder = decode_all(frame)
    assert len(out) == 1, decoder.stats
    assert decoder.stats.bytes_discarded == 0
    return out[0]


@given(targets(), seqs)
def test_targets_round_trip(m: Targets, seq: int) -> None:
    frame = encode(m, seq)
    assert len(frame) == wire_size(m.msg_id) == 57
    got = one(frame)
    assert isinstance(got, Targets) and got.seq == seq
    assert got.points[0] == m.points[0]  # float64, exact
    for (lat, lon), (glat, glon) in zip(m.points[1:], got.points[1:], strict=True):
        assert close(glat, lat, 0.5e-7 + 1e-12) and close(glon, lon, 0.5e-7 + 1e-12)
    assert close(got.v_north_m_s, m.v_north_m_s, 0.005 + 1e-9)
    assert close(got.v_east_m_s, m.v_east_m_s, 0.005 + 1e-9)
    assert angle_close(got.heading_deg, m.heading_deg, 0.005 + 1e-9)
    assert -180.0 <= got.heading_deg < 180.0
    assert encode(got, seq) == frame


@given(statuses(), seqs)
def test_status_round_trip(m: Status, seq: int) -> None:
    frame = encode(m, seq)
    got = one(frame)
    assert isinstance(got, Status) and got.seq == seq
    assert (got.antenna_lat_deg, got.antenna_lon_deg) == (m.antenna_lat_deg, m.antenna_lon_deg)
    assert (got.takeoff_lat_deg, got.takeoff_lon_deg) == (m.takeoff_lat_deg, m.takeoff_lon_deg)
    assert math.isclose(got.antenna_alt_m, m.antenna_alt_m, rel_tol=2**-23, abs_tol=1e-30)
    assert (got.gps_tow_ms, got.fix_type, got.satellites) == (
        m.gps_tow_ms,
        m.fix_type,
        m.satellites,
    )
    assert (got.flags, got.survey_id) == (m.flags, m.survey_id)
    if m.hdop is None:
        assert got.hdop is None
    else:
        assert got.hdop is not None and close(got.hdop, m.hdop, 0.005 + 1e-9)
    assert encode(got, seq) == frame


@given(surveys(), seqs)
def test_survey_round_trip(m: Survey, seq: int) -> None:
    frame = encode(m, seq)
    got = one(frame)
    assert isinstance(got, Survey) and (got.seq, got.survey_id) == (seq, m.survey_id)
    for (f, r), (gf, gr) in zip(m.offsets, got.offsets, strict=True):
        assert close(gf, f, 0.0005 + 1e-9) and close(gr, r, 0.0005 + 1e-9)
    assert encode(got, seq) == frame


@given(acks, seqs)
def test_ack_round_trip(m: Ack, seq: int) -> None:
    frame = encode(m, seq)
    assert one(frame) == Ack(m.acked_msg_id, m.acked_seq, m.result, seq)
    assert encode(one(frame), seq) == frame


@given(messages, seqs)
def test_decode_payload_matches_the_decoder(m: Message, seq: int) -> None:
    frame = encode(m, seq)
    assert decode_payload(m.msg_id, frame[5:-2], seq) == one(frame)


def test_heading_wraps_onto_minus_180() -> None:
    pts = tuple((32.0 + k * 1e-5, 118.0) for k in range(8))
    for heading, want in [(180.0, -180.0), (179.996, -180.0), (-180.0, -180.0), (540.0, -180.0)]:
        got = one(encode(Targets(pts, 0.0, 0.0, heading), 0))
        assert isinstance(got, Targets) and got.heading_deg == want


@given(messages, seqs)
def test_fast_builders_equal_the_constructors(m: Message, seq: int) -> None:
    if isinstance(m, Targets):
        built: Message = new_targets(m.points, m.v_north_m_s, m.v_east_m_s, m.heading_deg, seq)
        ref: Message = Targets(m.points, m.v_north_m_s, m.v_east_m_s, m.heading_deg, seq)
    elif isinstance(m, Status):
        values = [getattr(m, n) for n in m.__slots__]
        built, ref = new_status([*values[:-1], seq]), dataclasses.replace(m, seq=seq)
    elif isinstance(m, Survey):
        built, ref = new_survey(m.survey_id, m.offsets, seq), Survey(m.survey_id, m.offsets, seq)
    else:
        built = new_ack(m.acked_msg_id, m.acked_seq, m.result, seq)
        ref = Ack(m.acked_msg_id, m.acked_seq, m.result, seq)
    assert type(built) is type(ref)
    assert built == ref and hash(built) == hash(ref) and repr(built) == repr(ref)


@given(st.lists(acks, max_size=5))
def test_build_many(items: list[Ack]) -> None:
    columns = [[a.acked_msg_id for a in items], [a.acked_seq for a in items]]
    columns += [[a.result for a in items], [a.seq for a in items]]
    assert build_many(Ack, columns, len(items)) == items
