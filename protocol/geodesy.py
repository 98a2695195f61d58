"""Geodesy for a field a few hundred metres across.

The paper's flat-earth conversions (equations 5, 6, 10 and 11, on a sphere of radius r_e), an
exact local tangent plane on the WGS-84 ellipsoid to compare them with, and the rotation between
the platform body frame (forward, right) and north/east.
"""

from __future__ import annotations

import math
from typing import Final

R_E: Final = 6_378_137.0  # m, equatorial radius (the paper's r_e)
WGS84_A: Final = 6_378_137.0
WGS84_F: Final = 1.0 / 298.257223563
WGS84_E2: Final = WGS84_F * (2.0 - WGS84_F)


def flat_earth_offset(lat0: float, lon0: float, lat: float, lon: float) -> tuple[float, float]:
    """(north_m, east_m) of (lat, lon) from (lat0, lon0): equations 5 and 6.

    The cosine is taken at ``lat``, the point being placed, as the paper does.
    """
    north = math.radians(lat - lat0) * R_E
    east = math.radians(lon - lon0) * math.cos(math.radians(lat)) * R_E
    return north, east


def flat_earth_point(
    lat0: float, lon0: float, north_m: float, east_m: float
) -> tuple[float, float]:
    """(lat, lon) at (north_m, east_m) from (lat0, lon0): equations 10 and 11, the inverse."""
    lat = lat0 + math.degrees(north_m / R_E)
    lon = lon0 + math.degrees(east_m / (math.cos(math.radians(lat)) * R_E))
    return lat, lon


def paper_radii_m(lat: float) -> tuple[float, float]:
    """(r_m, r_n): the paper's meridian and prime-vertical radii, equations 3 and 4.

    First order in the flattening, so within about f^2 (1e-5) of the ellipsoid's own radii of
    curvature: a tenth of a millimetre over 15 m.
    """
    s2 = math.sin(math.radians(lat)) ** 2
    return R_E * (1.0 - 2.0 * WGS84_F + 3.0 * WGS84_F * s2), R_E * (1.0 + WGS84_F * s2)


def local_offset(
    lat0: float, lon0: float, lat: float, lon: float, alt_m: float = 0.0
) -> tuple[float, float]:
    """(north_m, east_m) of (lat, lon) from (lat0, lon0) on the ellipsoid: equations 1 and 2.

    Like :func:`flat_earth_offset` but with the radii of equations 3 and 4 (at ``lat``, the
    point being placed) instead of the equatorial radius, which overstates north offsets by
    0.4% at 32 degrees of latitude. This is what survey maths uses.
    """
    r_m, r_n = paper_radii_m(lat)
    north = math.radians(lat - lat0) * (r_m + alt_m)
    east = math.radians(lon - lon0) * math.cos(math.radians(lat)) * (r_n + alt_m)
    return north, east


def local_point(
    lat0: float, lon0: float, north_m: float, east_m: float, alt_m: float = 0.0
) -> tuple[float, float]:
    """(lat, lon) at (north_m, east_m) from (lat0, lon0): the inverse of :func:`local_offset`.

    The radii depend on the latitude sought, so it is found by fixed-point iteration; the
    radii change so slowly with latitude that three steps reach the last bit.
    """
    lat = lat0
    r_n = paper_radii_m(lat)[1]
    for _ in range(3):
        r_m, r_n = paper_radii_m(lat)
        lat = lat0 + math.degrees(north_m / (r_m + alt_m))
    r_n = paper_radii_m(lat)[1]
    lon = lon0 + math.degrees(east_m / (math.cos(math.radians(lat)) * (r_n + alt_m)))
    return lat, lon


def normalize_heading_deg(heading_deg: float) -> float:
    """Wrap a heading into [-180, 180)."""
    return (heading_deg + 180.0) % 360.0 - 180.0


def body_to_ned(forward_m: float, right_m: float, heading_deg: float) -> tuple[float, float]:
    """Rotate a body-frame offset (forward along the heading, right 90 deg clockwise) to N/E."""
    psi = math.radians(heading_deg)
    c, s = math.cos(psi), math.sin(psi)
    return forward_m * c - right_m * s, forward_m * s + right_m * c


def ned_to_body(north_m: float, east_m: float, heading_deg: float) -> tuple[float, float]:
    """The inverse of :func:`body_to_ned`: (forward_m, right_m)."""
    psi = math.radians(heading_deg)
    c, s = math.cos(psi), math.sin(psi)
    return north_m * c + east_m * s, -north_m * s + east_m * c


# --- exact local tangent plane on WGS-84 ------------------------------------------------------


def geodetic_to_ecef(lat: float, lon: float, alt_m: float = 0.0) -> tuple[float, float, float]:
    """Earth-centred, earth-fixed coordinates of a WGS-84 point."""
    phi, lam = math.radians(lat), math.radians(lon)
    sp, cp = math.sin(phi), math.cos(phi)
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * sp * sp)
    return (
        (n + alt_m) * cp * math.cos(lam),
        (n + alt_m) * cp * math.sin(lam),
        (n * (1.0 - WGS84_E2) + alt_m) * sp,
    )


def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """(lat, lon, alt_m) of an ECEF point (Bowring's iteration, converged to well under 1 um)."""
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - WGS84_E2))
    alt = 0.0
    for _ in range(6):
        s = math.sin(lat)
        n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * s * s)
        alt = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1.0 - WGS84_E2 * n / (n + alt)))
    return math.degrees(lat), math.degrees(lon), alt


def _enu_basis(lat0: float, lon0: float) -> tuple[tuple[float, float, float], ...]:
    phi, lam = math.radians(lat0), math.radians(lon0)
    sp, cp, sl, cl = math.sin(phi), math.cos(phi), math.sin(lam), math.cos(lam)
    east = (-sl, cl, 0.0)
    north = (-sp * cl, -sp * sl, cp)
    up = (cp * cl, cp * sl, sp)
    return north, east, up


def ltp_offset(
    lat0: float, lon0: float, lat: float, lon: float, alt0_m: float = 0.0, alt_m: float = 0.0
) -> tuple[float, float, float]:
    """(north_m, east_m, up_m) of a point in the exact tangent plane at (lat0, lon0, alt0)."""
    x0, y0, z0 = geodetic_to_ecef(lat0, lon0, alt0_m)
    x, y, z = geodetic_to_ecef(lat, lon, alt_m)
    d = (x - x0, y - y0, z - z0)
    return tuple(sum(b[i] * d[i] for i in range(3)) for b in _enu_basis(lat0, lon0))  # type: ignore[return-value]


def ltp_point(
    lat0: float, lon0: float, north_m: float, east_m: float, up_m: float = 0.0, alt0_m: float = 0.0
) -> tuple[float, float, float]:
    """(lat, lon, alt_m) of a tangent-plane offset from (lat0, lon0, alt0); inverts ltp_offset."""
    x0, y0, z0 = geodetic_to_ecef(lat0, lon0, alt0_m)
    n, e, u = _enu_basis(lat0, lon0)
    x = x0 + n[0] * north_m + e[0] * east_m + u[0] * up_m
    y = y0 + n[1] * north_m + e[1] * east_m + u[1] * up_m
    z = z0 + n[2] * north_m + e[2] * east_m + u[2] * up_m
    return ecef_to_geodetic(x, y, z)
