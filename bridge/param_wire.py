"""A parameter's value on the wire: PARAM_SET and PARAM_VALUE carry every value as a float.

ArduPilot casts an integer parameter to that float; PX4 copies the integer's four bytes into it
(MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE: an INT32 of 5 travels as the float whose bits
are 0x00000005). ``to_wire(value, integer, flavor)`` gives the float and the MAV_PARAM_TYPE to
send; ``from_wire(value, param_type, flavor)`` the number a PARAM_VALUE means.
"""

from __future__ import annotations

import struct
from typing import Final

REAL32: Final = 9  # MAV_PARAM_TYPE_REAL32
INT32: Final = 6  # MAV_PARAM_TYPE_INT32
#: MAV_PARAM_TYPE_UINT8 .. INT32: the integer types (PX4 sends its integers as INT32).
INTEGER_TYPES: Final = frozenset(range(1, 7))


def to_wire(value: float, integer: bool, flavor: str) -> tuple[float, int]:
    """The PARAM_SET float and type for ``value`` (an INT32 parameter when ``integer``)."""
    if not integer:
        return float(value), REAL32
    if flavor == "px4":
        return struct.unpack("<f", struct.pack("<i", round(value)))[0], INT32
    return float(round(value)), INT32


def from_wire(value: float, param_type: int, flavor: str) -> float:
    """The number a PARAM_VALUE's float stands for."""
    if flavor == "px4" and param_type in INTEGER_TYPES:
        return float(struct.unpack("<i", struct.pack("<f", value))[0])
    return float(value)
