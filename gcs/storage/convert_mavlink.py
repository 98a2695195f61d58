"""Between pymavlink messages and rows: every message by type, plus the typed tables.

Only the generated dialect's message objects are touched (``get_type``, ``get_srcSystem``,
``to_dict``); nothing here parses bytes.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

from gcs.storage.convert import Row, json_safe

HDG_UNKNOWN = 65535


class MavMessage(Protocol):
    """What the recorder needs of a pymavlink message."""

    def get_type(self) -> str: ...
    def get_srcSystem(self) -> int: ...
    def get_srcComponent(self) -> int: ...
    def to_dict(self) -> dict[str, Any]: ...


def message_row(session_id: int, link: str, t_s: float, msg: MavMessage) -> Row:
    fields = msg.to_dict()
    fields.pop("mavpackettype", None)
    return {
        "session_id": session_id,
        "link": link,
        "t_s": t_s,
        "msg_type": msg.get_type(),
        "system_id": msg.get_srcSystem(),
        "component_id": msg.get_srcComponent(),
        "fields": json_safe(fields),
    }


def position_row(session_id: int, link: str, t_s: float, msg: Any) -> Row:
    """GLOBAL_POSITION_INT: degE7, mm and cm/s on the wire; degrees, m and m/s here."""
    hdg = None if msg.hdg == HDG_UNKNOWN else msg.hdg / 100.0
    return {
        "session_id": session_id,
        "link": link,
        "t_s": t_s,
        "system_id": msg.get_srcSystem(),
        "time_boot_ms": msg.time_boot_ms,
        "lat_deg": msg.lat / 1e7,
        "lon_deg": msg.lon / 1e7,
        "alt_m": msg.alt / 1000.0,
        "relative_alt_m": msg.relative_alt / 1000.0,
        "v_north_m_s": msg.vx / 100.0,
        "v_east_m_s": msg.vy / 100.0,
        "v_down_m_s": msg.vz / 100.0,
        "heading_deg": hdg,
    }


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def attitude_row(session_id: int, link: str, t_s: float, msg: Any) -> Row:
    return {
        "session_id": session_id,
        "link": link,
        "t_s": t_s,
        "system_id": msg.get_srcSystem(),
        "time_boot_ms": msg.time_boot_ms,
        "roll_rad": _finite(msg.roll),
        "pitch_rad": _finite(msg.pitch),
        "yaw_rad": _finite(msg.yaw),
        "roll_rate_rad_s": _finite(msg.rollspeed),
        "pitch_rate_rad_s": _finite(msg.pitchspeed),
        "yaw_rate_rad_s": _finite(msg.yawspeed),
    }


def vehicle_rows(
    session_id: int, link: str, t_s: float, msg: MavMessage, typed: bool = True
) -> list[tuple[str, Row]]:
    """(table, row) pairs for one message: always vehicle_messages, plus a typed table unless
    ``typed`` is False (a message the station did not trust: ``VehicleMessage.trusted``)."""
    out = [("vehicle_messages", message_row(session_id, link, t_s, msg))]
    if not typed:
        return out
    kind = msg.get_type()
    if kind == "GLOBAL_POSITION_INT":
        out.append(("vehicle_positions", position_row(session_id, link, t_s, msg)))
    elif kind == "ATTITUDE":
        out.append(("vehicle_attitudes", attitude_row(session_id, link, t_s, msg)))
    return out
