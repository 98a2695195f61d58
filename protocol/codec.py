"""Wire layouts and the encoder: typed messages to envelope bytes and back.

One ``struct.Struct`` per layout, each size asserted against the spec. ``encode`` refuses a
value that does not fit its field with an ``EncodeError`` naming the field; ``decode_payload``
turns a checked payload into a message, with the per-type decoders the streaming receiver uses
(protocol.capture_build mirrors them with numpy). Decoding judges no values: the receivers do
that next (protocol.messages).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from typing import Final

from protocol.crc import CRC16
from protocol.errors import EncodeError, ProtocolError
from protocol.geodesy import normalize_heading_deg
from protocol.messages import (
    MSG_ACK,
    MSG_STATUS,
    MSG_SURVEY,
    MSG_TARGETS,
    N_POINTS,
    NAMES,
    PAYLOAD_LEN,
    Ack,
    Message,
    Status,
    Survey,
    Targets,
    new_ack,
    new_status,
    new_survey,
    targets_setters,
)

MAGIC: Final = b"\xeb\x90"
HEADER: Final = struct.Struct("<2sBBB")  # magic, msg_id, seq, len
CRC: Final = struct.Struct("<H")
TARGETS_LAYOUT: Final = struct.Struct("<dd14hhhh")
STATUS_LAYOUT: Final = struct.Struct("<ddfddIBBHBB")
SURVEY_LAYOUT: Final = struct.Struct("<I16i")
ACK_LAYOUT: Final = struct.Struct("<BBBB")

assert HEADER.size == 5
assert TARGETS_LAYOUT.size == PAYLOAD_LEN[MSG_TARGETS] == 50
assert STATUS_LAYOUT.size == PAYLOAD_LEN[MSG_STATUS] == 46
assert SURVEY_LAYOUT.size == PAYLOAD_LEN[MSG_SURVEY] == 68
assert ACK_LAYOUT.size == PAYLOAD_LEN[MSG_ACK] == 4

#: Bytes of envelope around a payload: magic, msg_id, seq, len before it, the CRC after.
OVERHEAD: Final = HEADER.size + CRC.size
DELTA_SCALE: Final = 1e7  # TARGETS point deltas are in 1e-7 deg
HDOP_UNKNOWN: Final = 0xFFFF
FLOAT32_MAX: Final = 3.4028234663852886e38

INT16 = (-32768, 32767)
UINT8 = (0, 255)
UINT16 = (0, 65535)
UINT32 = (0, 0xFFFFFFFF)
INT32 = (-(2**31), 2**31 - 1)


def wire_size(msg_id: int) -> int:
    """Total bytes on the wire of a message with this id."""
    return PAYLOAD_LEN[msg_id] + OVERHEAD


# --- field checks -------------------------------------------------------------------------


def _finite(field: str, value: float) -> float:
    if not isinstance(value, int | float) or isinstance(value, bool):
        raise EncodeError(field, value, "not a number")
    if not math.isfinite(value):
        raise EncodeError(field, value, "not finite")
    return float(value)


def _scaled(field: str, value: float, scale: float, bounds: tuple[int, int]) -> int:
    scaled = _finite(field, value) * scale  # may overflow to inf: refused below, not raised
    raw = round(scaled) if abs(scaled) < 2.0**62 else None
    if raw is None or not bounds[0] <= raw <= bounds[1]:
        lo, hi = bounds[0] / scale, bounds[1] / scale
        raise EncodeError(field, value, f"outside the field's range [{lo:g}, {hi:g}]")
    return raw


def _integer(field: str, value: int, bounds: tuple[int, int]) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise EncodeError(field, value, "not an integer")
    if not bounds[0] <= value <= bounds[1]:
        raise EncodeError(field, value, f"outside [{bounds[0]}, {bounds[1]}]")
    return value


def _pairs(field: str, pairs: object, what: str) -> list[tuple[float, float]]:
    """The eight (a, b) pairs of a TARGETS or SURVEY, or an EncodeError naming the field."""
    if not isinstance(pairs, tuple | list) or len(pairs) != N_POINTS:
        count = len(pairs) if isinstance(pairs, tuple | list) else pairs
        raise EncodeError(field, count, f"needs {N_POINTS} {what}")
    for k, pair in enumerate(pairs, start=1):
        if not isinstance(pair, tuple | list) or len(pair) != 2:
            raise EncodeError(f"{field}[{k}]", pair, "needs a pair of numbers")
    return [(p[0], p[1]) for p in pairs]


def _latlon(field: str, lat: float, lon: float) -> tuple[float, float]:
    lat = _finite(f"{field}.lat", lat)
    lon = _finite(f"{field}.lon", lon)
    if not -90.0 <= lat <= 90.0:
        raise EncodeError(f"{field}.lat", lat, "outside [-90, 90]")
    if not -180.0 <= lon <= 180.0:
        raise EncodeError(f"{field}.lon", lon, "outside [-180, 180]")
    return lat, lon


# --- payloads -----------------------------------------------------------------------------


def _pack_targets(m: Targets) -> bytes:
    points = _pairs("points", m.points, "(lat, lon) points")
    lat1, lon1 = _latlon("points[1]", *points[0])
    deltas: list[int] = []
    for k, (lat, lon) in enumerate(points[1:], start=2):
        lat, lon = _latlon(f"points[{k}]", lat, lon)
        deltas.append(_scaled(f"points[{k}].dlat", lat - lat1, DELTA_SCALE, INT16))
        deltas.append(_scaled(f"points[{k}].dlon", lon - lon1, DELTA_SCALE, INT16))
    heading = normalize_heading_deg(_finite("heading_deg", m.heading_deg))
    raw_heading = round(heading * 100.0)
    if raw_heading == 18000:  # 179.995 and above round onto -180
        raw_heading = -18000
    return TARGETS_LAYOUT.pack(
        lat1,
        lon1,
        *deltas,
        _scaled("v_north_m_s", m.v_north_m_s, 100.0, INT16),
        _scaled("v_east_m_s", m.v_east_m_s, 100.0, INT16),
        raw_heading,
    )


def _pack_status(m: Status) -> bytes:
    ant_lat, ant_lon = _latlon("antenna", m.antenna_lat_deg, m.antenna_lon_deg)
    to_lat, to_lon = _latlon("takeoff", m.takeoff_lat_deg, m.takeoff_lon_deg)
    alt = _finite("antenna_alt_m", m.antenna_alt_m)
    if abs(alt) > FLOAT32_MAX:
        raise EncodeError("antenna_alt_m", alt, "outside float32")
    hdop = HDOP_UNKNOWN if m.hdop is None else _scaled("hdop", m.hdop, 100.0, (0, HDOP_UNKNOWN - 1))
    return STATUS_LAYOUT.pack(
        ant_lat,
        ant_lon,
        alt,
        to_lat,
        to_lon,
        _integer("gps_tow_ms", m.gps_tow_ms, UINT32),
        _integer("fix_type", m.fix_type, UINT8),
        _integer("satellites", m.satellites, UINT8),
        hdop,
        _integer("flags", m.flags, UINT8),
        _integer("survey_id", m.survey_id, UINT8),
    )


def _pack_survey(m: Survey) -> bytes:
    raw: list[int] = []
    for k, (forward, right) in enumerate(_pairs("offsets", m.offsets, "offsets"), start=1):
        raw.append(_scaled(f"offsets[{k}].forward_m", forward, 1000.0, INT32))
        raw.append(_scaled(f"offsets[{k}].right_m", right, 1000.0, INT32))
    return SURVEY_LAYOUT.pack(_integer("survey_id", m.survey_id, UINT32), *raw)


def _pack_ack(m: Ack) -> bytes:
    return ACK_LAYOUT.pack(
        _integer("acked_msg_id", m.acked_msg_id, UINT8),
        _integer("acked_seq", m.acked_seq, UINT8),
        _integer("result", m.result, UINT8),
        0,
    )


def encode_payload(message: Message) -> bytes:
    """The payload bytes of a message, checked field by field."""
    if isinstance(message, Targets):
        return _pack_targets(message)
    if isinstance(message, Status):
        return _pack_status(message)
    if isinstance(message, Survey):
        return _pack_survey(message)
    if isinstance(message, Ack):
        return _pack_ack(message)
    raise EncodeError("message", message, "not a platform-link message")


def encode(message: Message, seq: int) -> bytes:
    """One whole envelope: magic, msg_id, seq, len, payload, CRC (little-endian)."""
    payload = encode_payload(message)
    body = bytes((message.msg_id, _integer("seq", seq, UINT8), len(payload))) + payload
    return MAGIC + body + CRC.pack(CRC16(body))


# --- decoding -----------------------------------------------------------------------------
# These run once per received message, so they unpack into locals and build the values through
# protocol.messages. The whole-capture decoder (protocol.capture) computes the very same floats
# with numpy: each is one IEEE operation on the same operands (x / 1e7, lat1 + delta, raw / 100).

Buffer = bytes | bytearray | memoryview
_new = object.__new__
_unpack_status = STATUS_LAYOUT.unpack_from
_unpack_survey = SURVEY_LAYOUT.unpack_from
_unpack_ack = ACK_LAYOUT.unpack_from


# int16 wire value (read as uint16, so it indexes directly) -> its float, precomputed with the
# same single division the numpy decoder does: table lookups cost less than int/float division.
DELTA_DEG_BY_U16 = [(u - 65536 if u >= 32768 else u) / 1e7 for u in range(65536)]
CENTI_BY_U16 = [(u - 65536 if u >= 32768 else u) / 100.0 for u in range(65536)]
unpack_targets_u16 = struct.Struct("<dd17H").unpack_from
_targets_setters = targets_setters()


def _targets(buf: Buffer, off: int, seq: int) -> Targets:
    (a, o, d2, e2, d3, e3, d4, e4, d5, e5, d6, e6, d7, e7, d8, e8, vn, ve, hd) = unpack_targets_u16(
        buf, off
    )
    t = DELTA_DEG_BY_U16
    c = CENTI_BY_U16
    s_points, s_vn, s_ve, s_hd, s_seq = _targets_setters
    m: Targets = _new(Targets)
    s_points(
        m,
        (
            (a, o),
            (a + t[d2], o + t[e2]),
            (a + t[d3], o + t[e3]),
            (a + t[d4], o + t[e4]),
            (a + t[d5], o + t[e5]),
            (a + t[d6], o + t[e6]),
            (a + t[d7], o + t[e7]),
            (a + t[d8], o + t[e8]),
        ),
    )
    s_vn(m, c[vn])
    s_ve(m, c[ve])
    # As on the wire: a heading off the spec's -18000..17999 is refused (protocol.messages), so
    # it is not wrapped here.
    s_hd(m, c[hd])
    s_seq(m, seq)
    return m


def _status(buf: Buffer, off: int, seq: int) -> Status:
    f = _unpack_status(buf, off)
    hdop = None if f[8] == HDOP_UNKNOWN else f[8] / 100.0
    return new_status((*f[:8], hdop, f[9], f[10], seq))


def _survey(buf: Buffer, off: int, seq: int) -> Survey:
    f = _unpack_survey(buf, off)
    offsets = tuple((f[k] / 1000.0, f[k + 1] / 1000.0) for k in range(1, 17, 2))
    return new_survey(f[0], offsets, seq)


def _ack(buf: Buffer, off: int, seq: int) -> Ack:
    mid, aseq, result, _reserved = _unpack_ack(buf, off)
    return new_ack(mid, aseq, result, seq)


#: msg_id -> payload decoder(buf, payload_offset, seq); payloads are CRC-checked before.
PAYLOAD_DECODERS: Final[dict[int, Callable[[Buffer, int, int], Message]]] = {
    MSG_TARGETS: _targets,
    MSG_STATUS: _status,
    MSG_SURVEY: _survey,
    MSG_ACK: _ack,
}


def decode_payload(msg_id: int, payload: Buffer, seq: int = 0) -> Message:
    """A message from its payload bytes (length already checked)."""
    if msg_id not in PAYLOAD_DECODERS:
        raise ProtocolError(f"msg_id {msg_id:#04x} is not a platform-link message")
    if len(payload) != PAYLOAD_LEN[msg_id]:
        raise ProtocolError(
            f"{NAMES[msg_id]} payload is {len(payload)} bytes, needs {PAYLOAD_LEN[msg_id]}"
        )
    return PAYLOAD_DECODERS[msg_id](payload, 0, seq)
