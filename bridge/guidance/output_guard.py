"""The last check before a set-point leaves: finite, on the wire's scale, inside the geofence.

The mission clamps every set-point to its geofence (``Geofence.clamp``); ``setpoint_problem``
is the check after that, where the pilot hands a set-point to the vehicle link or the backend:
a value that is not finite (a NaN from the platform's frame travels through every comparison),
too large for the wire's float32, or a position outside the fence gives the reason it must not
be sent. The pilot then sends nothing, counts it, raises one alarm and puts the helicopter in
its safe state.
"""

from __future__ import annotations

import math
from typing import Final

from bridge.guidance.gates import Geofence
from bridge.guidance.setpoint import SetPoint

FIELDS: Final = (
    "lat_deg", "lon_deg", "alt_m", "v_north_m_s", "v_east_m_s", "v_down_m_s", "yaw_deg",
)  # fmt: skip
#: The largest float32 (MAVLink's altitude, velocities and yaw are float32 on the wire).
FLOAT32_MAX: Final = 3.4028234663852886e38


def setpoint_problem(sp: SetPoint, fence: Geofence | None) -> str:
    """Why ``sp`` must not be sent ("" when it may); ``fence`` None: no take-off point yet."""
    for name in FIELDS:
        value = getattr(sp, name)
        if not math.isfinite(value):
            return f"{name} is not finite"
        if abs(value) > FLOAT32_MAX:
            return f"{name} is out of range"
    if not (abs(sp.lat_deg) <= 90.0 and abs(sp.lon_deg) <= 180.0):
        return "not a position on the Earth"
    if fence is None:
        return ""
    where = fence.outside(sp)
    return f"outside the geofence: {where}" if where else ""
