"""Survey maths: from marks to body-frame offsets, and from offsets to the eight points.

A survey is made with the platform still: the antenna's fix on its mount (the reference) and
the heading psi0, then the antenna set on each bucket point in turn. Each point's north/east
offset from the reference, rotated by -psi0, is its body offset (SPEC-platform-link.md,
"Geometry"). In motion, each point is the antenna fix plus its offset rotated by the heading.

North/east offsets here use the ellipsoid's radii (the paper's equations 1-4, via
protocol.geodesy.local_offset and local_point), not the equatorial radius of equations 5-6:
over 15 m the latter is off by 6 cm at 32 degrees of latitude, the former by 0.1 mm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from protocol.codec import DELTA_SCALE, INT16, INT32
from protocol.geodesy import body_to_ned, local_offset, local_point, ned_to_body
from protocol.messages import N_POINTS

Offsets = tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class Mark:
    """The mean of many fixes at one place, with the spread (1-sigma, horizontal, metres)."""

    lat_deg: float
    lon_deg: float
    spread_m: float
    n_fixes: int
    alt_m: float = 0.0


def mark_from_fixes(fixes: Sequence[tuple[float, float]], alts: Sequence[float] = ()) -> Mark:
    """Average (lat, lon) fixes into a mark; the spread is the horizontal RMS about the mean."""
    if not fixes:
        raise ValueError("a mark needs at least one fix")
    n = len(fixes)
    lat = math.fsum(f[0] for f in fixes) / n
    lon = math.fsum(f[1] for f in fixes) / n
    sq = 0.0
    for f_lat, f_lon in fixes:
        dn, de = local_offset(lat, lon, f_lat, f_lon)
        sq += dn * dn + de * de
    alt = math.fsum(alts) / len(alts) if alts else 0.0
    return Mark(lat, lon, math.sqrt(sq / n), n, alt)


def body_offsets(reference: Mark, heading0_deg: float, points: Sequence[Mark]) -> Offsets:
    """Body-frame (forward_m, right_m) of each point mark from the reference mark."""
    out = []
    for p in points:
        north, east = local_offset(reference.lat_deg, reference.lon_deg, p.lat_deg, p.lon_deg)
        out.append(ned_to_body(north, east, heading0_deg))
    return tuple(out)


def points_from_offsets(
    antenna_lat: float,
    antenna_lon: float,
    heading_deg: float,
    offsets: Sequence[tuple[float, float]],
) -> tuple[tuple[float, float], ...]:
    """The bucket points (lat, lon) from the antenna fix, the heading and the body offsets."""
    out = []
    for forward, right in offsets:
        north, east = body_to_ned(forward, right, heading_deg)
        out.append(local_point(antenna_lat, antenna_lon, north, east))
    return tuple(out)


def offsets_problems(offsets: Sequence[tuple[float, float]]) -> list[str]:
    """Why a set of offsets cannot be used (empty when it can).

    Checks the SURVEY field range (int32 mm) and that, at any heading, the points stay within
    the TARGETS deltas' int16 reach of point 1 (about 360 m of latitude; of longitude, less
    at high latitudes, so the check takes the radius with a margin at 60 degrees).
    """
    problems: list[str] = []
    if len(offsets) != N_POINTS:
        return [f"needs {N_POINTS} offsets, got {len(offsets)}"]
    for k, (f, r) in enumerate(offsets, start=1):
        if not (math.isfinite(f) and math.isfinite(r)):
            problems.append(f"point {k}: offset not finite")
        elif not all(INT32[0] <= round(v * 1000.0) <= INT32[1] for v in (f, r)):
            problems.append(f"point {k}: offset outside the SURVEY field")
    if problems:
        return problems
    # The delta between points k and 1 is at most their separation in any direction.
    reach_m = INT16[1] / DELTA_SCALE * math.pi / 180.0 * 6_378_137.0 * math.cos(math.radians(60))
    f1, r1 = offsets[0]
    for k, (f, r) in enumerate(offsets[1:], start=2):
        if math.hypot(f - f1, r - r1) > reach_m:
            problems.append(f"point {k}: {math.hypot(f - f1, r - r1):.1f} m from point 1")
    return problems


def paper_scaled_offset(
    north0_m: float, east0_m: float, heading0_deg: float, heading1_deg: float
) -> tuple[float, float]:
    """The original design's equations 7 and 8, kept only to show their error.

    Scales the survey-time north/east offset by sin(psi1)/sin(psi0) and cos(psi1)/cos(psi0):
    exact only for a point straight abeam of the antenna, and a division by zero when the
    survey heading is a multiple of 90 degrees (raises ZeroDivisionError then).
    """
    s0 = math.sin(math.radians(heading0_deg))
    c0 = math.cos(math.radians(heading0_deg))
    if abs(s0) < 1e-12 or abs(c0) < 1e-12:
        raise ZeroDivisionError(f"equations 7-8 divide by zero at survey heading {heading0_deg}")
    s1 = math.sin(math.radians(heading1_deg))
    c1 = math.cos(math.radians(heading1_deg))
    return s1 / s0 * north0_m, c1 / c0 * east0_m
