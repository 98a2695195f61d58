"""Paths the car follows: chains of straight lines and circular arcs, closed into loops.

Positions are local north/east metres from the course's origin; headings are radians, true,
clockwise from north; curvature is positive for a right-hand (clockwise) turn. ``Follower``
tracks the car's progress along a path and gives the cross-track error the steering law needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

TAU = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle into [-pi, pi)."""
    return (angle_rad + math.pi) % TAU - math.pi


@dataclass(frozen=True, slots=True)
class Segment:
    """A line (``curvature_1_m == 0``) or an arc, from a start point and heading."""

    north_m: float
    east_m: float
    heading_rad: float
    length_m: float
    curvature_1_m: float = 0.0

    def at(self, s_m: float) -> tuple[float, float, float]:
        """(north_m, east_m, heading_rad) at distance ``s_m`` from the start."""
        k = self.curvature_1_m
        h0 = self.heading_rad
        if k == 0.0:
            return self.north_m + s_m * math.cos(h0), self.east_m + s_m * math.sin(h0), h0
        cn, ce = self.centre()
        h = h0 + k * s_m
        return cn + math.sin(h) / k, ce - math.cos(h) / k, h

    def centre(self) -> tuple[float, float]:
        """Centre of an arc (to the right of the start for a right turn)."""
        k = self.curvature_1_m
        h0 = self.heading_rad
        return self.north_m - math.sin(h0) / k, self.east_m + math.cos(h0) / k

    def end(self) -> tuple[float, float, float]:
        return self.at(self.length_m)


class PathBuilder:
    """Chains segments end to start: ``PathBuilder(n, e, h).line(10).arc(0.2, 5).build()``."""

    def __init__(self, north_m: float, east_m: float, heading_rad: float) -> None:
        self._pose = (north_m, east_m, heading_rad)
        self._segments: list[Segment] = []

    def line(self, length_m: float) -> PathBuilder:
        return self._add(length_m, 0.0)

    def arc(self, curvature_1_m: float, angle_rad: float) -> PathBuilder:
        """A turn through ``angle_rad`` (positive) to the right (k > 0) or left (k < 0)."""
        return self._add(abs(angle_rad / curvature_1_m), curvature_1_m)

    def _add(self, length_m: float, curvature_1_m: float) -> PathBuilder:
        if length_m > 1e-9:
            seg = Segment(*self._pose, length_m, curvature_1_m)
            self._segments.append(seg)
            self._pose = seg.end()
        return self

    def build(self) -> Path:
        return Path(self._segments)


class Path:
    """A closed loop of segments; after the last one the car starts the first again."""

    def __init__(self, segments: Sequence[Segment]) -> None:
        if not segments:
            raise ValueError("a path needs at least one segment")
        self.segments = tuple(segments)
        self.length_m = math.fsum(s.length_m for s in segments)

    def start(self) -> tuple[float, float, float]:
        s = self.segments[0]
        return s.north_m, s.east_m, s.heading_rad

    def sample(self, step_m: float) -> list[tuple[float, float]]:
        """Points along the whole path every ``step_m`` (for plots and checks)."""
        out: list[tuple[float, float]] = []
        for seg in self.segments:
            n = max(1, math.ceil(seg.length_m / step_m))
            out.extend(seg.at(seg.length_m * i / n)[:2] for i in range(n))
        return out


class Follower:
    """Where the car is along a path: progress, cross-track error, path heading and curvature.

    Progress only moves forward through the segments, so a path that crosses itself (the
    figure-eight) is followed in order. ``update`` must be called often enough that the car
    moves less than a quarter turn of an arc between calls.
    """

    __slots__ = (
        "_heading",
        "_index",
        "_s",
        "cross_track_m",
        "curvature_1_m",
        "heading_rad",
        "laps",
        "path",
    )

    def __init__(self, path: Path) -> None:
        self.path = path
        self._index = 0
        self._s = 0.0
        self._heading = path.segments[0].heading_rad
        self.laps = 0
        self.cross_track_m = 0.0
        self.heading_rad = self._heading
        self.curvature_1_m = path.segments[0].curvature_1_m

    @property
    def segment_index(self) -> int:
        return self._index

    def update(self, north_m: float, east_m: float) -> float:
        """Project the car's position; returns the cross-track error (m, right of the path > 0)."""
        while True:
            seg = self.path.segments[self._index]
            s, heading, cross = self._project(seg, north_m, east_m)
            if s <= seg.length_m:
                break
            self._index += 1
            if self._index == len(self.path.segments):
                self._index = 0
                self.laps += 1
            nxt = self.path.segments[self._index]
            self._s = 0.0
            self._heading = nxt.heading_rad
        self._s = max(0.0, s)
        self._heading = heading
        self.cross_track_m = cross
        self.heading_rad = heading
        self.curvature_1_m = seg.curvature_1_m
        return cross

    def _project(self, seg: Segment, n: float, e: float) -> tuple[float, float, float]:
        k = seg.curvature_1_m
        if k == 0.0:
            c, s = math.cos(seg.heading_rad), math.sin(seg.heading_rad)
            dn, de = n - seg.north_m, e - seg.east_m
            return dn * c + de * s, seg.heading_rad, -dn * s + de * c
        cn, ce = seg.centre()
        dn, de = n - cn, e - ce
        sign = 1.0 if k > 0 else -1.0
        heading = math.atan2(sign * dn, -sign * de)
        heading = self._heading + wrap_pi(heading - self._heading)
        s = self._s + (heading - self._heading) / k
        return s, seg.heading_rad + k * s, sign * (1.0 / abs(k) - math.hypot(dn, de))
