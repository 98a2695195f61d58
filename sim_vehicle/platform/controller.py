"""The platform controller, sans-IO: what the real STM32 board did on its links.

It holds the survey offsets (a default set at start, replaced by a SURVEY that passes the checks
and answered with an ACK), turns each fix and heading into the eight bucket points, and sends
TARGETS (one per fix) on every link and STATUS (at ``status_rate_hz``) on the ground-station
links. Bytes come in through ``feed``; frames go out as ``OutFrame`` values with their send
time; time is whatever ``now`` the caller passes.

Sequence numbers: with ``seq_scope="link"`` (the default, SPEC-platform-link.md: "per sender and
link, +1 for every message sent") each link counts its own messages, so no link shows gaps that
are not losses, and a TARGETS frame has the same content on every link but its own seq. With
``seq_scope="sender"`` one counter runs over all messages, TARGETS frames are the same bytes on
every link, and a helicopter-only link sees a gap of one after every STATUS or ACK sent elsewhere.
"""

from __future__ import annotations

import binascii
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final, Literal

from protocol import Decoder, Message
from protocol.codec import CRC, MAGIC, encode_payload
from protocol.messages import (
    ACK_ACCEPTED,
    ACK_REJECTED,
    ACK_UNSUPPORTED,
    FLAG_INS_ALIGNED,
    FLAG_MOTION_ENABLED,
    FLAG_SURVEY_LOADED,
    FLAG_SURVEY_MODE,
    Ack,
    Status,
    Survey,
    Targets,
)
from protocol.survey import Offsets, offsets_problems, points_from_offsets

Role = Literal["heli", "gs"]
ROLES: Final = ("heli", "gs")


@dataclass(frozen=True, slots=True)
class ControllerConfig:
    """The controller's rates, survey limits and sequence policy."""

    status_rate_hz: float = 5.0
    #: A surveyed point further than this from the antenna is not physically on the platform.
    max_offset_m: float = 25.0
    #: Two points closer than this are a survey mistake (the same bucket marked twice).
    min_point_separation_m: float = 0.1
    seq_scope: Literal["link", "sender"] = "link"
    #: In survey mode the points would be computed from an antenna that is not on its mount.
    targets_in_survey_mode: bool = False
    default_survey_id: int = 0


@dataclass(frozen=True, slots=True)
class PlatformFix:
    """What the controller gets from its GPS/INS for one fix, in degrees and metres."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    v_north_m_s: float
    v_east_m_s: float
    heading_deg: float
    gps_tow_ms: int
    fix_type: int
    satellites: int
    hdop: float | None


@dataclass(frozen=True, slots=True)
class OutFrame:
    """One envelope to send on link ``link`` at ``time_s``."""

    time_s: float
    link: int
    data: bytes
    message: Message


def _envelope(msg_id: int, seq: int, payload: bytes) -> bytes:
    body = bytes((msg_id, seq, len(payload))) + payload
    return MAGIC + body + CRC.pack(binascii.crc_hqx(body, 0xFFFF))


class PlatformController:
    """The controller on the car: offsets, survey uploads, TARGETS and STATUS on its links."""

    def __init__(
        self,
        roles: Sequence[Role],
        default_offsets: Offsets,
        takeoff_latlon: tuple[float, float],
        config: ControllerConfig | None = None,
    ) -> None:
        self.config = config or ControllerConfig()
        for r in roles:
            if r not in ROLES:
                raise ValueError(f"link role must be heli or gs, got {r!r}")
        self.roles = tuple(roles)
        problems = self.survey_problems(default_offsets)
        if problems:
            raise ValueError(f"default offsets unusable: {problems[0]}")
        self.offsets: Offsets = tuple(default_offsets)
        self.survey_id = self.config.default_survey_id
        self.survey_loaded = False
        self.takeoff_latlon = takeoff_latlon
        self.ins_aligned = True
        self.survey_mode = False
        self.motion_enabled = True
        self.last_fix: PlatformFix | None = None
        self.fix_valid = False
        self.satellites = 0
        self.last_survey_problems: list[str] = []
        self._decoders = [Decoder() for _ in roles]
        self._seq = [0] * len(roles)
        self._sender_seq = 0
        self._status_period = 1.0 / self.config.status_rate_hz
        self._next_status: float | None = None

    @property
    def decoders(self) -> tuple[Decoder, ...]:
        """The receivers of the uplinks, one per link (their stats count what was rejected)."""
        return tuple(self._decoders)

    # --- sending -----------------------------------------------------------------------------

    def _next_seq(self, link: int) -> int:
        if self.config.seq_scope == "sender":
            seq = self._sender_seq
            self._sender_seq = (seq + 1) & 0xFF
            return seq
        seq = self._seq[link]
        self._seq[link] = (seq + 1) & 0xFF
        return seq

    def _send(self, message: Message, links: Sequence[int], now: float) -> list[OutFrame]:
        payload = encode_payload(message)
        if self.config.seq_scope == "sender":
            seq = self._next_seq(0)
            data = _envelope(message.msg_id, seq, payload)
            return [OutFrame(now, i, data, message) for i in links]
        out = []
        for i in links:
            out.append(
                OutFrame(now, i, _envelope(message.msg_id, self._next_seq(i), payload), message)
            )
        return out

    def _gs_links(self) -> list[int]:
        return [i for i, r in enumerate(self.roles) if r == "gs"]

    def flags(self) -> int:
        f = FLAG_INS_ALIGNED if self.ins_aligned else 0
        if self.survey_loaded:
            f |= FLAG_SURVEY_LOADED
        if self.survey_mode:
            f |= FLAG_SURVEY_MODE
        if self.motion_enabled:
            f |= FLAG_MOTION_ENABLED
        return f

    def on_fix(self, fix: PlatformFix | None, now: float, satellites: int = 0) -> list[OutFrame]:
        """A fix (or None: no fix) from the GPS/INS; returns the TARGETS to send, if any."""
        if fix is None:
            self.fix_valid = False
            self.satellites = satellites
            return []
        self.last_fix = fix
        self.fix_valid = True
        self.satellites = fix.satellites
        if self.survey_mode and not self.config.targets_in_survey_mode:
            return []
        points = points_from_offsets(fix.lat_deg, fix.lon_deg, fix.heading_deg, self.offsets)
        targets = Targets(points, fix.v_north_m_s, fix.v_east_m_s, fix.heading_deg)
        return self._send(targets, range(len(self.roles)), now)

    def poll(self, now: float) -> list[OutFrame]:
        """STATUS to the ground-station links when one is due."""
        if self._next_status is None:
            self._next_status = now
        if now + 1e-9 < self._next_status:
            return []
        self._next_status += self._status_period
        if self._next_status <= now:  # far behind (a long pause): no burst of stale STATUS
            self._next_status = now + self._status_period
        links = self._gs_links()
        return self._send(self.status(), links, now) if links else []

    def status(self) -> Status:
        """The STATUS the controller would send now."""
        fix = self.last_fix
        lat, lon, alt = (fix.lat_deg, fix.lon_deg, fix.alt_m) if fix else (0.0, 0.0, 0.0)
        return Status(
            lat,
            lon,
            alt,
            self.takeoff_latlon[0],
            self.takeoff_latlon[1],
            fix.gps_tow_ms if fix else 0,
            fix.fix_type if fix and self.fix_valid else 1,
            fix.satellites if fix and self.fix_valid else self.satellites,
            fix.hdop if fix and self.fix_valid else None,
            self.flags(),
            self.survey_id & 0xFF,
        )

    # --- receiving ---------------------------------------------------------------------------

    def feed(self, link: int, data: bytes, now: float) -> list[OutFrame]:
        """Bytes received on link ``link``; returns the ACKs to send back on it."""
        out: list[OutFrame] = []
        for m in self._decoders[link].feed(data):
            if isinstance(m, Survey):
                result = self.apply_survey(m)
            elif isinstance(m, Ack):
                continue
            else:
                result = ACK_UNSUPPORTED
            out += self._send(Ack(m.msg_id, m.seq, result), [link], now)
        return out

    def apply_survey(self, survey: Survey) -> int:
        """Take a survey's offsets if they pass the checks: ACK result 0, else 1 and no change."""
        problems = self.survey_problems(survey.offsets)
        self.last_survey_problems = problems
        if problems:
            return ACK_REJECTED
        self.offsets = tuple(survey.offsets)
        self.survey_id = survey.survey_id
        self.survey_loaded = True
        return ACK_ACCEPTED

    def survey_problems(self, offsets: Offsets) -> list[str]:
        """Why offsets cannot be used: the protocol's checks, then physical limits."""
        problems = offsets_problems(offsets)
        if problems:
            return problems
        limit = self.config.max_offset_m
        for k, (f, r) in enumerate(offsets, start=1):
            if math.hypot(f, r) > limit:
                problems.append(
                    f"point {k}: {math.hypot(f, r):.2f} m from the antenna (limit {limit:g} m)"
                )
        sep = self.config.min_point_separation_m
        for i in range(len(offsets)):
            for j in range(i + 1, len(offsets)):
                if math.dist(offsets[i], offsets[j]) < sep:
                    problems.append(f"points {i + 1} and {j + 1} are closer than {sep:g} m")
        return problems
