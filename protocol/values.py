"""The receiver's value rules: a message whose CRC is good but whose values are not is refused.

SPEC-platform-link.md, "Receiving": a CRC proves that the bytes are the sender's, not that the
sender is sane (nor that no one forged the CRC). Each decoded message is judged here, once,
where it enters; one that fails is not yielded but counted as ``invalid_values`` and described
in one line. Both decoders (protocol.decoder, protocol.capture) decide with :func:`check`, on
the very floats they would yield, so they refuse the same messages; their fast paths only pick
which messages need the judgement (a superset of the refused ones).

The encoder does not apply these limits: it refuses what does not fit the wire (and any
non-finite value); a receiver refuses what fits but cannot be true.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

from protocol.messages import Ack, Message, Status, Survey, Targets

#: The fastest platform the receiver believes, m/s (the car carries buckets; 180 km/h is not
#: a platform, it is a fault or a forgery).
MAX_PLATFORM_SPEED_M_S: Final = 50.0
MAX_SPEED_SQ: Final = MAX_PLATFORM_SPEED_M_S * MAX_PLATFORM_SPEED_M_S
#: The antenna altitudes the receiver believes, m above mean sea level.
MIN_ALT_M: Final = -500.0
MAX_ALT_M: Final = 10_000.0
#: MAVLink GPS_FIX_TYPE goes up to 8 (PPP).
MAX_FIX_TYPE: Final = 8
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
