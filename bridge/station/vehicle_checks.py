"""Values on the vehicle link, checked where they enter: ``invalid_reason(msg)``.

A MAVLink message whose CRC (and signature) is good may still carry values no vehicle can
have: a NaN attitude, a latitude of 200 degrees. ``invalid_reason`` returns one line naming
the first bad field of the messages the bridge reads (the vehicle state, the mission, the
console's track), or None. The station takes such a message as no data: it is counted in the
link's ``invalid_values``, published as a ``LinkEvent`` ``invalid`` and kept only raw.
Integer fields are finite by nature; for them the check is the range.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Final

LAT_E7_MAX: Final = 90 * 10**7
LON_E7_MAX: Final = 180 * 10**7
HDG_UNKNOWN: Final = 0xFFFF
HDG_CDEG_MAX: Final = 35999
ANGLE_MAX_RAD: Final = 2 * math.pi  # a little beyond the [-pi, pi] autopilots send
GPS_FIX_TYPE_MAX: Final = 8  # GPS_FIX_TYPE_PPP


def _lat_lon(lat_e7: int, lon_e7: int) -> str | None:
    if abs(lat_e7) > LAT_E7_MAX:
        return f"latitude {lat_e7 / 1e7:g} out of range"
    if abs(lon_e7) > LON_E7_MAX:
        return f"longitude {lon_e7 / 1e7:g} out of range"
    return None


def _finite(msg: Any, *names: str) -> str | None:
    for name in names:
        value = getattr(msg, name)
        values = value if isinstance(value, list | tuple) else (value,)
        if not all(math.isfinite(v) for v in values):
            return f"{name} {value} is not finite"
    return None


def _global_position(msg: Any) -> str | None:
    bad = _lat_lon(msg.lat, msg.lon)
    if bad is None and msg.hdg != HDG_UNKNOWN and not 0 <= msg.hdg <= HDG_CDEG_MAX:
        bad = f"heading {msg.hdg / 100:g} out of range"
    return bad


def _attitude(msg: Any) -> str | None:
    bad = _finite(msg, "roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed")
    if bad is None:
        for name in ("roll", "pitch", "yaw"):
            if abs(getattr(msg, name)) > ANGLE_MAX_RAD:
                return f"{name} {getattr(msg, name):g} rad out of range"
    return bad


def _gps_raw(msg: Any) -> str | None:
    bad = _lat_lon(msg.lat, msg.lon)
    if bad is None and not 0 <= msg.fix_type <= GPS_FIX_TYPE_MAX:
        bad = f"fix type {msg.fix_type} unknown"
    return bad


def _home(msg: Any) -> str | None:
    # Only the position is read. ``q`` and the local and approach vectors may be NaN: MAVLink
    # lets a sender mark them unknown, and ArduPilot's HOME_POSITION always has q = NaN.
    return _lat_lon(msg.latitude, msg.longitude)


def _local_position(msg: Any) -> str | None:
    return _finite(msg, "x", "y", "z", "vx", "vy", "vz")


_CHECKS: Final[dict[str, Callable[[Any], str | None]]] = {
    "GLOBAL_POSITION_INT": _global_position,
    "ATTITUDE": _attitude,
    "GPS_RAW_INT": _gps_raw,
    "HOME_POSITION": _home,
    "LOCAL_POSITION_NED": _local_position,
}


def invalid_reason(msg: Any) -> str | None:
    """Why ``msg``'s values cannot be taken (``"ATTITUDE roll nan is not finite"``), or None."""
    kind = str(msg.get_type())
    check = _CHECKS.get(kind)
    if check is None:
        return None
    bad = check(msg)
    return None if bad is None else f"{kind} from {msg.get_srcSystem()}: {bad}"
