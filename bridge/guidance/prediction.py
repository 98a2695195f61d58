"""Latency compensation: predict a bucket point to the moment a set-point takes effect.

The platform is a rigid body. Its GPS antenna moves with the velocity ``v`` that TARGETS
carries, and the whole body turns at the rate ``w`` estimated from successive headings. Over a
short horizon ``h`` both are taken as constant in the body frame (a constant turn rate and
velocity model), which is exact for a car on a circle and for a car driving straight:

    antenna:  a(h) = a + M(w h) v,   M = [[sin(wh)/w, -(1-cos wh)/w], [(1-cos wh)/w, sin(wh)/w]]
    point:    p(h) = a(h) + R(w h) (p - a),   R(t) = [[cos t, -sin t], [sin t, cos t]]

in (north, east) coordinates with the heading clockwise from north. ``p - a`` (the point's
"arm" from the antenna) is the survey's body offset rotated by the heading, so the points
swing round the antenna as the platform turns instead of being merely translated. The point's
velocity at ``h`` (the set-point's feed-forward) is ``R(wh) v + w (-arm_e(h), arm_n(h))``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from protocol.codec import normalize_heading_deg

#: Bytes on the wire of one TARGETS message (envelope included).
TARGETS_WIRE_BYTES = 57
#: Bytes on the wire of one MAVLink 2 SET_POSITION_TARGET_GLOBAL_INT (53 payload + 12).
SETPOINT_WIRE_BYTES = 65


def transmission_time_s(n_bytes: int, baud: int | None) -> float:
    """Time a serial line takes to carry ``n_bytes`` with 8N1 framing (10 bits a byte)."""
    if baud is None or baud <= 0:
        return 0.0
    return n_bytes * 10.0 / baud


@dataclass(frozen=True, slots=True)
class LinkTiming:
    """What delays a target between the platform's fix and the helicopter's reaction.

    ``platform_baud``: the platform link (None for a network link: no transmission time);
    ``fix_latency_s``: the platform's own delay from fix to first byte; ``vehicle_baud``: the
    helicopter link, for the set-point's own transmission; ``lead_s``: how long the autopilot
    takes to act on a set-point. With the velocity feed-forward a position loop follows a
    steadily moving set-point without lag, so the default is 0; raise it for an autopilot
    that filters or queues its set-points.
    """

    platform_baud: int | None = 57_600
    fix_latency_s: float = 0.0
    vehicle_baud: int | None = None
    lead_s: float = 0.0

    def fix_time_s(self, arrival_s: float, n_bytes: int = TARGETS_WIRE_BYTES) -> float:
        """When the fix in a message that arrived at ``arrival_s`` was taken."""
        return arrival_s - transmission_time_s(n_bytes, self.platform_baud) - self.fix_latency_s

    def effect_time_s(self, now: float) -> float:
        """When a set-point sent at ``now`` takes effect in the helicopter."""
        return now + transmission_time_s(SETPOINT_WIRE_BYTES, self.vehicle_baud) + self.lead_s


@dataclass(frozen=True, slots=True)
class Motion:
    """The platform's motion at a fix: antenna velocity, heading and turn rate."""

    v_north_m_s: float
    v_east_m_s: float
    heading_deg: float
    turn_rate_deg_s: float = 0.0


def _rotate(n: float, e: float, angle_rad: float) -> tuple[float, float]:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return c * n - s * e, s * n + c * e


def _arc_factors(w_rad_s: float, h_s: float) -> tuple[float, float]:
    """(sin(wh)/w, (1-cos(wh))/w), by series when wh is tiny."""
    th = w_rad_s * h_s
    if abs(th) < 1e-4:
        return h_s - w_rad_s * w_rad_s * h_s**3 / 6.0, w_rad_s * h_s * h_s / 2.0
    return math.sin(th) / w_rad_s, (1.0 - math.cos(th)) / w_rad_s


def displacement_ne(
    motion: Motion, arm_ne: tuple[float, float], horizon_s: float
) -> tuple[float, float]:
    """How far (north_m, east_m) a point with this arm from the antenna moves in ``horizon_s``."""
    w = math.radians(motion.turn_rate_deg_s)
    a, b = _arc_factors(w, horizon_s)
    vn, ve = motion.v_north_m_s, motion.v_east_m_s
    rn, re = arm_ne
    qn, qe = _rotate(rn, re, w * horizon_s)
    return a * vn - b * ve + qn - rn, b * vn + a * ve + qe - re


def velocity_ne(
    motion: Motion, arm_ne: tuple[float, float], horizon_s: float
) -> tuple[float, float]:
    """The point's own velocity (north_m_s, east_m_s) at ``horizon_s``."""
    w = math.radians(motion.turn_rate_deg_s)
    th = w * horizon_s
    vn, ve = _rotate(motion.v_north_m_s, motion.v_east_m_s, th)
    rn, re = _rotate(arm_ne[0], arm_ne[1], th)
    return vn - w * re, ve + w * rn


def predicted_heading_deg(motion: Motion, horizon_s: float) -> float:
    """The heading after ``horizon_s`` of turning at the estimated rate, in [-180, 180)."""
    return normalize_heading_deg(motion.heading_deg + motion.turn_rate_deg_s * horizon_s)


class TurnRateEstimator:
    """The platform's turn rate from successive headings: a least-squares slope over a window.

    Headings are unwrapped across +-180 degrees. A gap longer than ``max_gap_s`` restarts the
    estimate (an old heading says nothing about the present turn).
    """

    def __init__(self, window_s: float = 0.3, max_gap_s: float = 1.0) -> None:
        self._window_s = window_s
        self._max_gap_s = max_gap_s
        self._samples: deque[tuple[float, float]] = deque()

    def update(self, time_s: float, heading_deg: float) -> float:
        """Add a heading at its fix time; returns the current estimate in deg/s."""
        if self._samples:
            last_t, last_h = self._samples[-1]
            if time_s <= last_t or time_s - last_t > self._max_gap_s:
                self._samples.clear()
                self._samples.append((time_s, heading_deg))
                return 0.0
            heading_deg = last_h + normalize_heading_deg(heading_deg - last_h)
        self._samples.append((time_s, heading_deg))
        while self._samples[-1][0] - self._samples[0][0] > self._window_s + 1e-9:
            self._samples.popleft()
        return self.rate_deg_s

    @property
    def rate_deg_s(self) -> float:
        """The least-squares slope of heading over time (0 with fewer than two samples)."""
        n = len(self._samples)
        if n < 2:
            return 0.0
        mt = sum(t for t, _ in self._samples) / n
        mh = sum(h for _, h in self._samples) / n
        stt = sum((t - mt) ** 2 for t, _ in self._samples)
        if stt <= 0.0:
            return 0.0
        return sum((t - mt) * (h - mh) for t, h in self._samples) / stt
