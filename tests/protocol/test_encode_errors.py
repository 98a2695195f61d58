"""The encoder refuses what does not fit, with an EncodeError that names the field."""

from __future__ import annotations

import pytest

from protocol import Ack, EncodeError, ProtocolError, Status, Survey, Targets, encode

PTS = tuple((32.0355 + k * 1e-5, 118.8145 + k * 1e-5) for k in range(8))
NAN, INF = float("nan"), float("inf")


def status(**kw: object) -> Status:
    base: dict[str, object] = dict(
        antenna_lat_deg=32.0,
        antenna_lon_deg=118.0,
        antenna_alt_m=10.0,
        takeoff_lat_deg=32.0,
        takeoff_lon_deg=118.0,
        gps_tow_ms=0,
        fix_type=3,
        satellites=9,
        hdop=1.0,
        flags=0,
        survey_id=0,
    )
    base.update(kw)
    return Status(**base)  # type: ignore[arg-type]


def with_point(k: int, lat: float, lon: float) -> tuple[tuple[float, float], ...]:
    pts = list(PTS)
    pts[k - 1] = (lat, lon)
    return tuple(pts)


CASES = [
    (Targets(with_point(3, PTS[0][0] + 0.0033, PTS[0][1]), 0, 0, 0), "points[3].dlat"),
    (Targets(with_point(8, PTS[0][0], PTS[0][1] - 0.004), 0, 0, 0), "points[8].dlon"),
    (Targets(with_point(2, NAN, 118.0), 0, 0, 0), "points[2].lat"),
    (Targets(with_point(1, 32.0, INF), 0, 0, 0), "points[1].lon"),
    (Targets(with_point(1, 95.0, 118.0), 0, 0, 0), "points[1].lat"),
    (Targets(PTS, 327.68, 0.0, 0.0), "v_north_m_s"),
    (Targets(PTS, 0.0, -400.0, 0.0), "v_east_m_s"),
    (Targets(PTS, 1e307, 0.0, 0.0), "v_north_m_s"),  # overflows to inf when scaled
    (Targets(PTS, 0.0, 0.0, NAN), "heading_deg"),
    (Targets(PTS, 0.0, 0.0, INF), "heading_deg"),
    (Targets(PTS[:7], 0.0, 0.0, 0.0), "points"),
    (Targets((*PTS, PTS[0]), 0.0, 0.0, 0.0), "points"),
    (Targets((*PTS[:7], (1.0, 2.0, 3.0)), 0.0, 0.0, 0.0), "points[8]"),  # type: ignore[arg-type]
    (Targets(PTS, "fast", 0.0, 0.0), "v_north_m_s"),  # type: ignore[arg-type]
    (Survey(1, ((0.0, 0.0),) * 7), "offsets"),
    (Survey(1, ((0.0, 0.0),) * 7 + ((3e6, 0.0),)), "offsets[8].forward_m"),
    (Survey(1, ((0.0, NAN),) * 8), "offsets[1].right_m"),
    (Survey(-1, ((0.0, 0.0),) * 8), "survey_id"),
    (Survey(2**32, ((0.0, 0.0),) * 8), "survey_id"),
    (status(antenna_alt_m=1e39), "antenna_alt_m"),
    (status(hdop=655.35), "hdop"),
    (status(fix_type=256), "fix_type"),
    (status(satellites=-1), "satellites"),
    (status(gps_tow_ms=2**32), "gps_tow_ms"),
    (status(flags=True), "flags"),
    (status(takeoff_lon_deg=181.0), "takeoff.lon"),
    (Ack(256, 0, 0), "acked_msg_id"),
    (Ack(1, 1.5, 0), "acked_seq"),  # type: ignore[arg-type]
]


@pytest.mark.parametrize(("message", "field"), CASES)
def test_refusal_names_the_field(message: object, field: str) -> None:
    with pytest.raises(EncodeError) as info:
        encode(message, 0)  # type: ignore[arg-type]
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}=")
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ProtocolError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("seq", [-1, 256, 1.0, None, True])
def test_seq_out_of_range(seq: object) -> None:
    with pytest.raises(EncodeError) as info:
        encode(Ack(1, 2, 0), seq)  # type: ignore[arg-type]
    assert info.value.field == "seq"


def test_not_a_message() -> None:
    with pytest.raises(EncodeError) as info:
        encode("TARGETS", 0)  # type: ignore[arg-type]
    assert info.value.field == "message"


def test_limits_that_fit() -> None:
    edge = with_point(2, PTS[0][0] + 0.0032767, PTS[0][1] - 0.0032768)
    assert len(encode(Targets(edge, 327.67, -327.68, 179.99), 255)) == 57
    assert len(encode(status(hdop=655.34, antenna_alt_m=3.4e38), 0)) == 53
