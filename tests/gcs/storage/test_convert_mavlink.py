"""Vehicle messages to rows: every message kept, typed tables only for trusted ones."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.station.mavlink_parser import MavlinkParser
from gcs.storage.convert_mavlink import vehicle_rows


def test_untrusted_messages_are_kept_but_not_typed() -> None:
    mav = mavlink.MAVLink(None, 2, 1)
    pos = mav.global_position_int_encode(0, 320_000_000, 1_180_000_000, 5000, 5000, 0, 0, 0, 0)
    (msg,) = MavlinkParser().feed(bytes(pos.pack(mav)))
    assert [t for t, _ in vehicle_rows(1, "heli", 0.0, msg)] == [
        "vehicle_messages",
        "vehicle_positions",
    ]
    rows = vehicle_rows(1, "heli", 0.0, msg, typed=False)
    assert [t for t, _ in rows] == ["vehicle_messages"] and rows[0][1]["system_id"] == 2
