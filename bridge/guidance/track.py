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
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from bridge.guidance.prediction import (
    Motion,
    displacement_ne,
    predicted_heading_deg,
    velocity_ne,
)
from protocol.codec import normalize_heading_deg
from protocol.geodesy import body_to_ned, local_offset, local_point, ned_to_body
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
