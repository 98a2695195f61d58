"""The four platform-link messages as immutable typed values, in SI units and degrees.

Wire integers become these values in the decoder and never travel further
(SPEC-platform-link.md, "Messages"). The decoders build them through the fast constructors at
the end of this file.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, fields
from itertools import repeat
from typing import Any, Final, TypeVar

MSG_TARGETS: Final = 0x01
MSG_STATUS: Final = 0x02
MSG_SURVEY: Final = 0x03
MSG_ACK: Final = 0x04

#: Number of bucket points; 1-4 grab points, 5-8 place points.
N_POINTS: Final = 8

#: STATUS flag bits.
FLAG_INS_ALIGNED: Final = 0x01
FLAG_SURVEY_LOADED: Final = 0x02
FLAG_SURVEY_MODE: Final = 0x04
FLAG_MOTION_ENABLED: Final = 0x08

#: ACK results.
ACK_ACCEPTED: Final = 0
ACK_REJECTED: Final = 1
ACK_UNSUPPORTED: Final = 2

LatLon = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Targets:
    """The original 50-byte frame: eight bucket points, platform velocity and heading.

    ``points`` holds eight (lat_deg, lon_deg) pairs, point 1 first.
    """

    points: tuple[LatLon, ...]
    v_north_m_s: float
    v_east_m_s: float
    heading_deg: float
    seq: int = 0

    msg_id = MSG_TARGETS
    name = "TARGETS"


@dataclass(frozen=True, slots=True)
class Status:
    """The platform's own state for the ground station. ``hdop`` is None when unknown."""

    antenna_lat_deg: float
    antenna_lon_deg: float
    antenna_alt_m: float
    takeoff_lat_deg: float
    takeoff_lon_deg: float
    gps_tow_ms: int
    fix_type: int
    satellites: int
    hdop: float | None
    flags: int
    survey_id: int
    seq: int = 0

    msg_id = MSG_STATUS
    name = "STATUS"

    @property
    def ins_aligned(self) -> bool:
        return bool(self.flags & FLAG_INS_ALIGNED)

    @property
    def survey_loaded(self) -> bool:
        return bool(self.flags & FLAG_SURVEY_LOADED)

    @property
    def survey_mode(self) -> bool:
        return bool(self.flags & FLAG_SURVEY_MODE)

    @property
    def motion_enabled(self) -> bool:
        return bool(self.flags & FLAG_MOTION_ENABLED)


@dataclass(frozen=True, slots=True)
class Survey:
    """Body-frame offsets of the eight points from the antenna: (forward_m, right_m) pairs."""

    survey_id: int
    offsets: tuple[tuple[float, float], ...]
    seq: int = 0

    msg_id = MSG_SURVEY
    name = "SURVEY"


@dataclass(frozen=True, slots=True)
class Ack:
    """The platform's answer to a SURVEY (or any other request)."""

    acked_msg_id: int
    acked_seq: int
    result: int
    seq: int = 0

    msg_id = MSG_ACK
    name = "ACK"


Message = Targets | Status | Survey | Ack

#: Payload length each msg_id requires.
PAYLOAD_LEN: Final[dict[int, int]] = {MSG_TARGETS: 50, MSG_STATUS: 46, MSG_SURVEY: 68, MSG_ACK: 4}
NAMES: Final[dict[int, str]] = {
    MSG_TARGETS: "TARGETS",
    MSG_STATUS: "STATUS",
    MSG_SURVEY: "SURVEY",
    MSG_ACK: "ACK",
}


# Building message values fast, without the frozen dataclass ``__init__``.
#
# A frozen dataclass's ``__init__`` sets every field through ``object.__setattr__``, which costs
# more than decoding the payload. The decoders here build the same objects from
# ``object.__new__`` and the slots' own descriptors (C calls, no Python frame per field). The
# result is indistinguishable from calling the class: same type, same fields, equal and hashable
# the same way (the message classes have no ``__post_init__``; a test holds that).

M = TypeVar("M", Targets, Status, Survey, Ack)
_new = object.__new__


def _setters(cls: type[Any]) -> tuple[Callable[[object, object], None], ...]:
    setters = tuple(getattr(cls, f.name).__set__ for f in fields(cls))
    assert len(setters) == len(cls.__slots__), f"{cls.__name__}: a field is not a slot"
    return setters


_TARGETS = _setters(Targets)
_STATUS = _setters(Status)
_SURVEY = _setters(Survey)
_ACK = _setters(Ack)
_BY_CLASS: dict[type[Any], tuple[Callable[[object, object], None], ...]] = {
    Targets: _TARGETS,
    Status: _STATUS,
    Survey: _SURVEY,
    Ack: _ACK,
}


def targets_setters() -> tuple[Callable[[object, object], None], ...]:
    """The slot setters of Targets, in field order, for a decoder that inlines the build."""
    return _TARGETS


def new_targets(
    points: tuple[LatLon, ...], v_north_m_s: float, v_east_m_s: float, heading_deg: float, seq: int
) -> Targets:
    """``Targets(points, v_north_m_s, v_east_m_s, heading_deg, seq)``, built fast."""
    p, vn, ve, hd, sq = _TARGETS
    m: Targets = _new(Targets)
    p(m, points)
    vn(m, v_north_m_s)
    ve(m, v_east_m_s)
    hd(m, heading_deg)
    sq(m, seq)
    return m


def new_survey(survey_id: int, offsets: tuple[tuple[float, float], ...], seq: int) -> Survey:
    """``Survey(survey_id, offsets, seq)``, built fast."""
    sid, off, sq = _SURVEY
    m: Survey = _new(Survey)
    sid(m, survey_id)
    off(m, offsets)
    sq(m, seq)
    return m


def new_ack(acked_msg_id: int, acked_seq: int, result: int, seq: int) -> Ack:
    """``Ack(acked_msg_id, acked_seq, result, seq)``, built fast."""
    mid, aseq, res, sq = _ACK
    m: Ack = _new(Ack)
    mid(m, acked_msg_id)
    aseq(m, acked_seq)
    res(m, result)
    sq(m, seq)
    return m


def new_status(values: Sequence[object]) -> Status:
    """``Status(*values)`` with all twelve fields given, built fast."""
    m: Status = _new(Status)
    for setter, value in zip(_STATUS, values, strict=True):
        setter(m, value)
    return m


def build_many(cls: type[M], columns: Sequence[Iterable[object]], count: int) -> list[M]:
    """``count`` instances of ``cls``, field k of instance j taken from ``columns[k]``'s j-th.

    Every column must give ``count`` values, in the class's field order.
    """
    setters = _BY_CLASS[cls]
    if len(columns) != len(setters):
        raise ValueError(f"{cls.__name__} has {len(setters)} fields, got {len(columns)} columns")
    objs: list[M] = list(map(_new, repeat(cls, count)))
    for setter, column in zip(setters, columns, strict=True):
        deque(map(setter, objs, column), maxlen=0)
    return objs


# The receiver's value rules: a message whose CRC is good but whose values are not is refused.
#
# SPEC-platform-link.md, "Receiving": a CRC proves that the bytes are the sender's, not that the
# sender is sane (nor that no one forged the CRC). Each decoded message is judged here, once,
# where it enters; one that fails is not yielded but counted as ``invalid_values`` and described
# in one line. Both decoders (protocol.decoder, protocol.capture) decide with :func:`check`, on
# the very floats they would yield, so they refuse the same messages; their fast paths only pick
# which messages need the judgement (a superset of the refused ones).
#
# The encoder does not apply these limits: it refuses what does not fit the wire (and any
# non-finite value); a receiver refuses what fits but cannot be true.

#: The fastest platform the receiver believes, m/s (the car carries buckets; 180 km/h is not
#: a platform, it is a fault or a forgery).
MAX_PLATFORM_SPEED_M_S: Final = 50.0
MAX_SPEED_SQ: Final = MAX_PLATFORM_SPEED_M_S * MAX_PLATFORM_SPEED_M_S
#: The antenna altitudes the receiver believes, m above mean sea level.
MIN_ALT_M: Final = -500.0
MAX_ALT_M: Final = 10_000.0
#: MAVLink GPS_FIX_TYPE goes up to 8 (PPP).
MAX_FIX_TYPE: Final = 8
#: GPS_FIX_TYPE values by name, as the console and the mission's alarms say them.
FIX_NAMES: Final = {
    0: "no GPS", 1: "no fix", 2: "2D", 3: "3D", 4: "DGPS", 5: "RTK float", 6: "RTK fixed",
    7: "static", 8: "PPP",
}  # fmt: skip
#: gps_tow is milliseconds into a GPS week.
WEEK_MS: Final = 604_800_000
#: The furthest a surveyed bucket point may lie from the antenna, m.
MAX_SURVEY_REACH_M: Final = 1000.0
MAX_ACK_RESULT: Final = 2
#: A TARGETS point 1 this far from the poles and the antimeridian puts all eight points in
#: range whatever the deltas (an int16 delta reaches 0.0032768 deg): the decoders' fast test.
LAT_SAFE_DEG: Final = 89.996
LON_SAFE_DEG: Final = 179.996
#: Descriptions of refused messages a decoder keeps until they are taken (the newest).
INVALID_KEPT: Final = 64


@dataclass(frozen=True, slots=True)
class Invalid:
    """Why a message is refused: its first field that fails, the value, the rule."""

    field: str
    value: float | int
    reason: str

    def describe(self, m: Message) -> str:
        """One line: ``TARGETS seq 17: points[1].lat is inf (not finite)``."""
        return f"{m.name} seq {m.seq}: {self.field} is {self.value!r} ({self.reason})"


def _in(field: str, value: float, lo: float, hi: float) -> Invalid | None:
    if lo <= value <= hi:  # False for NaN
        return None
    if not math.isfinite(value):
        return Invalid(field, value, "not finite")
    return Invalid(field, value, f"outside [{lo:g}, {hi:g}]")


def _latlon(field: str, lat: float, lon: float) -> Invalid | None:
    return _in(f"{field}.lat", lat, -90.0, 90.0) or _in(f"{field}.lon", lon, -180.0, 180.0)


def speed_ok(v_north_m_s: float, v_east_m_s: float) -> bool:
    """hypot(v_north, v_east) at most MAX_PLATFORM_SPEED_M_S (as the numpy decoder tests it)."""
    return v_north_m_s * v_north_m_s + v_east_m_s * v_east_m_s <= MAX_SPEED_SQ


def check_targets(m: Targets) -> Invalid | None:
    for k, (lat, lon) in enumerate(m.points, start=1):
        bad = _latlon(f"points[{k}]", lat, lon)
        if bad is not None:
            return bad
    if not speed_ok(m.v_north_m_s, m.v_east_m_s):
        speed = round(math.hypot(m.v_north_m_s, m.v_east_m_s), 2)
        return Invalid("speed", speed, f"over {MAX_PLATFORM_SPEED_M_S:g} m/s")
    if not -180.0 <= m.heading_deg < 180.0:  # raw -18000 .. 17999
        return Invalid("heading_deg", m.heading_deg, "outside [-180, 180)")
    return None


def check_status(m: Status) -> Invalid | None:
    bad = (
        _latlon("antenna", m.antenna_lat_deg, m.antenna_lon_deg)
        or _in("antenna_alt_m", m.antenna_alt_m, MIN_ALT_M, MAX_ALT_M)
        or _latlon("takeoff", m.takeoff_lat_deg, m.takeoff_lon_deg)
    )
    if bad is None and m.fix_type > MAX_FIX_TYPE:
        bad = Invalid("fix_type", m.fix_type, f"outside [0, {MAX_FIX_TYPE}]")
    if bad is None and m.gps_tow_ms >= WEEK_MS:
        bad = Invalid("gps_tow_ms", m.gps_tow_ms, f"a week is {WEEK_MS} ms")
    return bad


def check_survey(m: Survey) -> Invalid | None:
    for k, (forward, right) in enumerate(m.offsets, start=1):
        if not forward * forward + right * right <= MAX_SURVEY_REACH_M * MAX_SURVEY_REACH_M:
            reach = round(math.hypot(forward, right), 3)
            return Invalid(f"offsets[{k}]", reach, f"reach over {MAX_SURVEY_REACH_M:g} m")
    return None


def check_ack(m: Ack) -> Invalid | None:
    if m.result > MAX_ACK_RESULT:
        return Invalid("result", m.result, f"outside [0, {MAX_ACK_RESULT}]")
    return None


def check(m: Message) -> Invalid | None:
    """The first rule a decoded message breaks, or None if the receiver may take it."""
    if isinstance(m, Targets):
        return check_targets(m)
    if isinstance(m, Status):
        return check_status(m)
    if isinstance(m, Survey):
        return check_survey(m)
    return check_ack(m)
