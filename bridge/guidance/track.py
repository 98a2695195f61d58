"""The dead-reckoned platform track the jump gate holds each TARGETS frame against.

The platform is a rigid body: an antenna (a reference point) with the frames' velocity,
heading and a turn rate, and the eight bucket points at fixed body arms from it (the survey's
offsets; without a survey the arms are taken from the first frame, about the points'
centroid). ``predicted(at_s)`` carries the track forward with the constant turn-rate model of
``prediction.py``; ``residual`` says how far a frame is from it; ``corrected`` moves the track
towards an accepted frame by at most what the time since the last correction allows
(``Budget``). The budgets grow with time, never with the number of frames: a frame every
millisecond moves the track no further than one every 50 ms, so a stream of frames each
shifted a little further cannot walk it.

Also here: the prediction maths (``Motion``, ``displacement_ne``, ``velocity_ne``), the link
timing (``LinkTiming``), the turn-rate estimate and the glide after a re-anchor (``Glide``).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from protocol.geodesy import (
    body_to_ned,
    local_offset,
    local_point,
    ned_to_body,
    normalize_heading_deg,
)
from protocol.messages import LatLon, Targets

Arms = tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class Budget:
    """How far one correction may move the track: rates times the time since the last one."""

    position_m_s: float
    velocity_m_s2: float
    heading_deg_s: float
    turn_deg_s2: float
    turn_time_constant_s: float


@dataclass(frozen=True, slots=True)
class Residual:
    """How far a frame is from the track: worst point, velocity and heading differences."""

    position_m: float
    velocity_m_s: float
    heading_deg: float


@dataclass(frozen=True, slots=True)
class Track:
    """The platform's antenna (or reference point) and motion at ``time_s``, with the arms."""

    time_s: float
    lat_deg: float
    lon_deg: float
    motion: Motion
    arms: Arms

    @classmethod
    def start(
        cls, targets: Targets, time_s: float, offsets: Sequence[tuple[float, float]]
    ) -> Track:
        """A track through one frame; ``offsets`` are the survey's (empty: arms from the frame)."""
        hdg = targets.heading_deg
        motion = Motion(targets.v_north_m_s, targets.v_east_m_s, hdg)
        lat0, lon0 = targets.points[0]
        rel = [local_offset(lat0, lon0, lat, lon) for lat, lon in targets.points]
        if offsets and len(offsets) == len(rel):
            arms: Arms = tuple((f, r) for f, r in offsets)
        else:
            cn = math.fsum(n for n, _ in rel) / len(rel)
            ce = math.fsum(e for _, e in rel) / len(rel)
            arms = tuple(ned_to_body(n - cn, e - ce, hdg) for n, e in rel)
        an, ae = _antenna_ne(rel, arms, hdg)
        lat, lon = local_point(lat0, lon0, an, ae)
        return cls(time_s, lat, lon, motion, arms)

    def predicted(self, at_s: float) -> Track:
        """The track dead-reckoned to ``at_s`` (backwards too, for a frame out of order)."""
        h = at_s - self.time_s
        m = self.motion
        dn, de = displacement_ne(m, (0.0, 0.0), h)
        vn, ve = velocity_ne(m, (0.0, 0.0), h)
        lat, lon = local_point(self.lat_deg, self.lon_deg, dn, de)
        motion = Motion(vn, ve, predicted_heading_deg(m, h), m.turn_rate_deg_s)
        return Track(at_s, lat, lon, motion, self.arms)

    def points(self) -> tuple[LatLon, ...]:
        """The bucket points where the track puts them at its ``time_s``."""
        hdg = self.motion.heading_deg
        return tuple(
            local_point(self.lat_deg, self.lon_deg, *body_to_ned(f, r, hdg)) for f, r in self.arms
        )

    def with_arms(self, offsets: Sequence[tuple[float, float]]) -> Track:
        """The same points held with the survey's arms: the antenna refitted to them."""
        pts = self.points()
        lat0, lon0 = pts[0]
        rel = [local_offset(lat0, lon0, lat, lon) for lat, lon in pts]
        arms: Arms = tuple((f, r) for f, r in offsets)
        an, ae = _antenna_ne(rel, arms, self.motion.heading_deg)
        lat, lon = local_point(lat0, lon0, an, ae)
        return Track(self.time_s, lat, lon, self.motion, arms)

    def residual(self, targets: Targets) -> Residual:
        """How far ``targets`` is from this track (predict it to the frame's time first)."""
        worst = 0.0
        for (lat0, lon0), (lat1, lon1) in zip(self.points(), targets.points, strict=False):
            worst = max(worst, math.hypot(*local_offset(lat0, lon0, lat1, lon1)))
        m = self.motion
        dv = math.hypot(targets.v_north_m_s - m.v_north_m_s, targets.v_east_m_s - m.v_east_m_s)
        dh = abs(normalize_heading_deg(targets.heading_deg - m.heading_deg))
        return Residual(worst, dv, dh)

    def corrected(self, targets: Targets, time_s: float, budget: Budget) -> Track:
        """The track at ``time_s`` moved towards an accepted frame, each part within budget.

        A frame no later than the track changes nothing (a burst or one out of order).
        """
        h = time_s - self.time_s
        if h <= 0.0:
            return self
        p = self.predicted(time_s)
        m = p.motion
        dh = normalize_heading_deg(targets.heading_deg - m.heading_deg)
        heading = m.heading_deg + _clamp(dh, budget.heading_deg_s * h)
        turn = m.turn_rate_deg_s + _clamp(dh / budget.turn_time_constant_s, budget.turn_deg_s2 * h)
        dvn, dve = _clamp_ne(
            targets.v_north_m_s - m.v_north_m_s,
            targets.v_east_m_s - m.v_east_m_s,
            budget.velocity_m_s2 * h,
        )
        rel = [local_offset(p.lat_deg, p.lon_deg, lat, lon) for lat, lon in targets.points]
        an, ae = _antenna_ne(rel, p.arms, heading)
        dn, de = _clamp_ne(an, ae, budget.position_m_s * h)
        lat, lon = local_point(p.lat_deg, p.lon_deg, dn, de)
        motion = Motion(
            m.v_north_m_s + dvn, m.v_east_m_s + dve, normalize_heading_deg(heading), turn
        )
        return Track(time_s, lat, lon, motion, p.arms)


def _antenna_ne(
    rel: Sequence[tuple[float, float]], arms: Arms, heading_deg: float
) -> tuple[float, float]:
    """The antenna's (north, east) from the points' offsets and arms: the mean of each fit."""
    fits = [
        (n - an, e - ae)
        for (n, e), (an, ae) in zip(
            rel, (body_to_ned(f, r, heading_deg) for f, r in arms), strict=False
        )
    ]
    return math.fsum(n for n, _ in fits) / len(fits), math.fsum(e for _, e in fits) / len(fits)


def _clamp(x: float, limit: float) -> float:
    return max(-limit, min(limit, x))


def _clamp_ne(n: float, e: float, limit: float) -> tuple[float, float]:
    d = math.hypot(n, e)
    if d <= limit or d == 0.0:
        return n, e
    k = limit / d
    return n * k, e * k


# Latency compensation: predict a bucket point to the moment a set-point takes effect.
#
# The platform is a rigid body. Its GPS antenna moves with the velocity ``v`` that TARGETS
# carries, and the whole body turns at the rate ``w`` estimated from successive headings. Over a
# short horizon ``h`` both are taken as constant in the body frame (a constant turn rate and
# velocity model), which is exact for a car on a circle and for a car driving straight:
#
# antenna:  a(h) = a + M(w h) v,   M = [[sin(wh)/w, -(1-cos wh)/w], [(1-cos wh)/w, sin(wh)/w]]
# point:    p(h) = a(h) + R(w h) (p - a),   R(t) = [[cos t, -sin t], [sin t, cos t]]
#
# in (north, east) coordinates with the heading clockwise from north. ``p - a`` (the point's
# "arm" from the antenna) is the survey's body offset rotated by the heading, so the points
# swing round the antenna as the platform turns instead of being merely translated. The point's
# velocity at ``h`` (the set-point's feed-forward) is ``R(wh) v + w (-arm_e(h), arm_n(h))``.

#: Bytes on the wire of one TARGETS message (envelope included).
TARGETS_WIRE_BYTES = 57
#: Bytes on the wire of one STATUS message (envelope included).
STATUS_WIRE_BYTES = 53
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
    #: Estimate the latency online (``bridge.guidance.latency``) and fly with the estimate;
    #: ``fix_latency_s`` is then the fallback, used until the estimate is made or if it cannot be.
    estimate_latency: bool = True
    #: The station's wall clock keeps GPS time (NTP, PTP or a GPS receiver at the station):
    #: it can stand in for the autopilot's SYSTEM_TIME in the latency estimate.
    station_clock_synced: bool = False

    def fix_time_s(
        self,
        arrival_s: float,
        n_bytes: int = TARGETS_WIRE_BYTES,
        fix_latency_s: float | None = None,
    ) -> float:
        """When the fix in a message that arrived at ``arrival_s`` was taken (with the
        configured latency, or ``fix_latency_s``: the estimate)."""
        latency = self.fix_latency_s if fix_latency_s is None else fix_latency_s
        return arrival_s - transmission_time_s(n_bytes, self.platform_baud) - latency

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

    Times are the fixes' on the platform's own timeline (``PlatformTimeline``), not arrivals:
    frames that arrive in a burst are still 50 ms apart. Headings are unwrapped across +-180
    degrees. A gap longer than ``max_gap_s`` restarts the estimate (an old heading says nothing
    about the present turn).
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


# The glide: an accepted frame never moves the predicted points by more than a margin at once.
#
# When a new fix puts a point further than ``band_m`` from where the previous fix put it (the
# gate re-anchored on a new track, or a frame came after a long gap) the difference beyond the
# band is kept as an offset on that point, and the offset shrinks at ``speed_m_s``. So the
# set-point moves with the platform's predicted motion plus at most ``speed_m_s``: a re-anchor
# glides instead of throwing the helicopter across the deck. Pure: times are passed in.

Offset = tuple[float, float]


class Glide:
    """Per-point (north_m, east_m) offsets, each shrinking at ``speed_m_s`` from ``time_s``."""

    def __init__(self, speed_m_s: float, band_m: float) -> None:
        self.speed_m_s = speed_m_s
        self.band_m = band_m
        self._time_s = 0.0
        self._offsets: tuple[Offset, ...] = ()

    def offset(self, point_no: int, at_s: float) -> Offset:
        """What to add to point ``point_no``'s prediction at ``at_s``."""
        if not self._offsets:
            return 0.0, 0.0
        n, e = self._offsets[point_no - 1]
        size = math.hypot(n, e)
        if size == 0.0:
            return 0.0, 0.0
        left = size - self.speed_m_s * max(at_s - self._time_s, 0.0)
        if left <= 0.0:
            return 0.0, 0.0
        return n * left / size, e * left / size

    def moved(self, at_s: float, before: Sequence[LatLon], after: Sequence[LatLon]) -> None:
        """A new fix moved the points from ``before`` to ``after`` (both predicted to ``at_s``)."""
        offsets: list[Offset] = []
        for k, ((lat0, lon0), (lat1, lon1)) in enumerate(zip(before, after, strict=True), 1):
            cn, ce = self.offset(k, at_s)
            dn, de = _beyond(*local_offset(lat1, lon1, lat0, lon0), self.band_m)
            offsets.append((cn + dn, ce + de))
        self._time_s = at_s
        self._offsets = tuple(offsets) if any(n or e for n, e in offsets) else ()


def _beyond(n: float, e: float, band_m: float) -> Offset:
    """The part of (n, e) beyond ``band_m`` (zero inside it)."""
    d = math.hypot(n, e)
    if d <= band_m:
        return 0.0, 0.0
    k = 1.0 - band_m / d
    return n * k, e * k
