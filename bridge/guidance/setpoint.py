"""The set-point guidance produces: where the reference point should be, and how fast."""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True, slots=True)
class SetPoint:
    """A position (WGS-84, altitude above mean sea level), a velocity feed-forward and a yaw.

    ``time_s`` is the moment (on the run's clock) the set-point is meant to take effect.
    Velocities are north, east, down (NED, as MAVLink has them); yaw is clockwise from north.
    """

    time_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    v_north_m_s: float = 0.0
    v_east_m_s: float = 0.0
    v_down_m_s: float = 0.0
    yaw_deg: float = 0.0

    def moved(self, lat_deg: float, lon_deg: float) -> SetPoint:
        """The same set-point at another horizontal position, with no horizontal feed-forward."""
        return replace(self, lat_deg=lat_deg, lon_deg=lon_deg, v_north_m_s=0.0, v_east_m_s=0.0)
