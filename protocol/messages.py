"""The four platform-link messages as immutable typed values, in SI units and degrees.

Wire integers become these values in the decoder and never travel further
(SPEC-platform-link.md, "Messages").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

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
