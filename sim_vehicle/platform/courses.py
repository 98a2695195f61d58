"""The courses the car drives: the original back-and-forth line, a circle, a figure-eight, and a
closed loop through waypoints read from a CSV or JSON file.

Every course is a closed ``Path`` in local north/east metres around an origin (lat, lon). The
line course turns round at each end with a keyhole turn (60 degrees away, 300 back, 60 onto the
line again), because a car with front steering cannot turn on the spot; its turns use
``turn_radius_m``, which must exceed the car's smallest turning circle.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path as FilePath

from protocol.geodesy import local_offset
from sim_vehicle.platform.path import Path, PathBuilder, Segment, wrap_pi

#: The original test field (Table 2 of the paper), about 32.0356 N, 118.8146 E.
FIELD_LAT_DEG = 32.0356
FIELD_LON_DEG = 118.8146
COURSE_NAMES = ("line", "circle", "figure8")
#: The largest corner radius a waypoint file may ask for.
MAX_RADIUS_M = 1000.0


class CourseError(ValueError):
    """A course that cannot be built or a waypoint file that cannot be read (one line)."""


@dataclass(frozen=True, slots=True)
class Course:
    """A closed path and the origin of its local frame."""

    name: str
    path: Path
    origin_lat_deg: float = FIELD_LAT_DEG
    origin_lon_deg: float = FIELD_LON_DEG

    def max_turn_rate_deg_s(self, speed_m_s: float) -> float:
        """The fastest the path turns at ``speed_m_s``: speed over its tightest arc's radius."""
        kmax = max((abs(s.curvature_1_m) for s in self.path.segments), default=0.0)
        return math.degrees(speed_m_s * kmax)


def line_course(
    length_m: float = 30.0, heading_deg: float = 0.0, turn_radius_m: float = 6.0
) -> Path:
    """Back and forth along a straight line centred on the origin, turning round at each end."""
    h = math.radians(heading_deg)
    n0 = -length_m / 2.0 * math.cos(h)
    e0 = -length_m / 2.0 * math.sin(h)
    k = 1.0 / turn_radius_m
    b = PathBuilder(n0, e0, h)
    for _ in range(2):
        b.line(length_m).arc(k, math.pi / 3).arc(-k, 5 * math.pi / 3).arc(k, math.pi / 3)
    return b.build()


def circle_course(radius_m: float = 15.0) -> Path:
    """Clockwise round a circle centred on the origin, starting west of it heading north."""
    return PathBuilder(0.0, -radius_m, 0.0).arc(1.0 / radius_m, 2 * math.pi).build()


def figure8_course(radius_m: float = 10.0) -> Path:
    """Two circles touching at the origin: clockwise round the east one, then the west one."""
    k = 1.0 / radius_m
    return PathBuilder(0.0, 0.0, 0.0).arc(k, 2 * math.pi).arc(-k, 2 * math.pi).build()


def waypoint_path(
    points_ne: Sequence[tuple[float, float]],
    turn_radius_m: float = 6.0,
    radii_m: Sequence[float | None] | None = None,
) -> Path:
    """A closed loop through the points (north_m, east_m), corners rounded with arcs.

    ``radii_m`` (one per point, None for ``turn_radius_m``) gives each corner its own radius.
    Two points make the back-and-forth line between them. A corner too tight for its arc's
    tangent lengths gets a smaller radius, which the car cannot always hold: it cuts the corner.
    """
    pts, radii = _dedupe(points_ne, radii_m or [None] * len(points_ne))
    if len(pts) < 2:
        raise CourseError("a waypoint course needs at least two distinct points")
    if len(pts) == 2:
        (n0, e0), (n1, e1) = pts
        length = math.hypot(n1 - n0, e1 - e0)
        path = line_course(length, math.degrees(math.atan2(e1 - e0, n1 - n0)), turn_radius_m)
        return Path([_shift(s, (n0 + n1) / 2, (e0 + e1) / 2) for s in path.segments])
    m = len(pts)
    headings = [_bearing(pts[i], pts[(i + 1) % m]) for i in range(m)]
    lengths = [math.dist(pts[i], pts[(i + 1) % m]) for i in range(m)]
    tangents = []
    for i in range(m):  # the corner at point i, between edge i-1 and edge i
        turn = wrap_pi(headings[i] - headings[i - 1])
        r_i = radii[i]
        radius = turn_radius_m if r_i is None else r_i
        t = radius * math.tan(abs(turn) / 2.0) if abs(turn) > 1e-6 else 0.0
        tangents.append((min(t, 0.5 * lengths[i - 1], 0.5 * lengths[i]), turn))
    segments: list[Segment] = []
    for i in range(m):
        t_start, _ = tangents[i]
        t_end, turn = tangents[(i + 1) % m]
        n, e = pts[i]
        h = headings[i]
        line_len = lengths[i] - t_start - t_end
        b = PathBuilder(n + t_start * math.cos(h), e + t_start * math.sin(h), h).line(line_len)
        if t_end > 0.0:
            radius = t_end / math.tan(abs(turn) / 2.0)
            b.arc(math.copysign(1.0 / radius, turn), abs(turn))
        segments.extend(b.build().segments)
    return Path(segments)


def _shift(seg: Segment, dn: float, de: float) -> Segment:
    return Segment(
        seg.north_m + dn, seg.east_m + de, seg.heading_rad, seg.length_m, seg.curvature_1_m
    )


def _bearing(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _dedupe(
    points: Sequence[tuple[float, float]], radii: Sequence[float | None]
) -> tuple[list[tuple[float, float]], list[float | None]]:
    out: list[tuple[float, float]] = []
    out_r: list[float | None] = []
    for p, r in zip(points, radii, strict=True):
        if not out or math.dist(out[-1], p) > 0.01:
            out.append(p)
            out_r.append(r)
    if len(out) > 2 and math.dist(out[0], out[-1]) <= 0.01:
        out.pop()
        out_r.pop()
    return out, out_r


def build_course(spec: str, turn_radius_m: float = 6.0) -> Course:
    """``line``, ``circle``, ``figure8`` or the name of a waypoint file (CSV or JSON)."""
    if spec == "line":
        return Course("line", line_course(turn_radius_m=turn_radius_m))
    if spec == "circle":
        return Course("circle", circle_course())
    if spec == "figure8":
        return Course("figure8", figure8_course())
    wp = read_waypoints(spec)
    if wp.frame == "ne":
        return Course(spec, waypoint_path(wp.points, turn_radius_m, wp.radii_m))
    lat0, lon0 = wp.points[0]
    ne = [local_offset(lat0, lon0, lat, lon) for lat, lon in wp.points]
    return Course(spec, waypoint_path(ne, turn_radius_m, wp.radii_m), lat0, lon0)


@dataclass(frozen=True, slots=True)
class Waypoints:
    """A waypoint file's points in its frame ("latlon" or "ne"), and each corner's radius."""

    frame: str
    points: list[tuple[float, float]]
    radii_m: list[float | None]


def read_waypoints(filename: str) -> Waypoints:
    """The waypoints of a file; a waypoint file must name its columns.

    CSV: a header row ``lat,lon`` or ``north,east`` (metres from the field), then one point a
    row. JSON: a list of objects with ``lat``/``lon`` or ``north``/``east`` keys. An optional
    ``radius`` column (key) gives the corner at that point its own radius in metres (blank:
    the course's default, 6 m).
    """
    path = FilePath(filename)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CourseError(f"cannot read course file {filename}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise CourseError(f"course file {filename} is not text") from None
    if path.suffix.lower() == ".json":
        rows = _json_rows(filename, text)
    else:
        rows = _csv_rows(filename, text)
    return _points(filename, rows)


def _json_rows(filename: str, text: str) -> list[dict[str, object]]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CourseError(f"{filename}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
        raise CourseError(f"{filename}: expected a JSON list of objects with lat/lon or north/east")
    return data


def _csv_rows(filename: str, text: str) -> list[dict[str, object]]:
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    reader = csv.DictReader(lines, skipinitialspace=True)
    if reader.fieldnames is None:
        raise CourseError(f"{filename}: empty course file")
    reader.fieldnames = [f.strip().lower() for f in reader.fieldnames]
    return [dict(r) for r in reader]


def _points(filename: str, rows: list[dict[str, object]]) -> Waypoints:
    if not rows:
        raise CourseError(f"{filename}: no waypoints")
    keys = set(rows[0])
    if {"lat", "lon"} <= keys:
        frame, a, b = "latlon", "lat", "lon"
    elif {"north", "east"} <= keys:
        frame, a, b = "ne", "north", "east"
    else:
        raise CourseError(f"{filename}: columns must be lat,lon or north,east (got {sorted(keys)})")
    out, radii = [], []
    for i, row in enumerate(rows, start=1):
        try:
            x, y = float(row[a]), float(row[b])  # type: ignore[arg-type]
        except (KeyError, TypeError, ValueError):
            raise CourseError(f"{filename}: waypoint {i} is not two numbers") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise CourseError(f"{filename}: waypoint {i} is not finite")
        if frame == "latlon" and not (-90 <= x <= 90 and -180 <= y <= 180):
            raise CourseError(f"{filename}: waypoint {i} is not a latitude/longitude")
        out.append((x, y))
        radii.append(_radius(filename, i, row.get("radius")))
    return Waypoints(frame, out, radii)


def _radius(filename: str, i: int, value: object) -> float | None:
    """A corner's radius from its cell: None when blank, else a positive number of metres."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    try:
        r = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        r = math.nan
    if not (math.isfinite(r) and 0.0 < r <= MAX_RADIUS_M):
        raise CourseError(f"{filename}: waypoint {i}'s radius must be 0-{MAX_RADIUS_M:g} m")
    return r
