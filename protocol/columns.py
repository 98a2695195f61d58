"""A capture's messages as columns: one numpy structured array per message type.

For replay and import, where messages become database rows or are re-emitted, Python objects
are the expensive part (a ``Targets`` is about 30 of them). Here every field is decoded with
whole-column numpy operations, into SI units and degrees, with the very floats the streaming
decoder computes (each one IEEE operation on the same operands: ``lat1 + d / 1e7``,
``raw / 100.0``, ``raw / 1000.0``). Every row also holds ``index``, the message's place in
stream order among all types, and ``offset``, the byte offset of its magic in the capture.

The field names are the storage tables' column names (gcs.storage.models): TARGETS has
``lat1_deg, lon1_deg, ... lat8_deg, lon8_deg``; STATUS has the Status fields, with ``hdop``
NaN when unknown; SURVEY has ``forward1_m, right1_m, ... forward8_m, right8_m``.
"""

from __future__ import annotations

from typing import Final

import numpy as np
import numpy.typing as npt

from protocol.codec import HDOP_UNKNOWN
from protocol.messages import MSG_ACK, MSG_STATUS, MSG_SURVEY, MSG_TARGETS, N_POINTS, PAYLOAD_LEN

Int = npt.NDArray[np.int64]
Bytes = npt.NDArray[np.uint8]
Rows = npt.NDArray[np.void]
F8 = npt.NDArray[np.float64]

_ROW: Final = [("index", "<i8"), ("offset", "<i8")]
_POINTS: Final = [(f"{ax}{k}_deg", "<f8") for k in range(1, N_POINTS + 1) for ax in ("lat", "lon")]
_OFFSETS: Final = [
    (f"{ax}{k}_m", "<f8") for k in range(1, N_POINTS + 1) for ax in ("forward", "right")
]

#: One row per message; aligned, so the float columns are read and written at full speed.
TARGETS_COLUMNS: Final = np.dtype(
    [
        *_ROW,
        *_POINTS,
        *[(name, "<f8") for name in ("v_north_m_s", "v_east_m_s", "heading_deg")],
        ("seq", "u1"),
    ],
    align=True,
)
_STATUS_FLOATS: Final = [
    "antenna_lat_deg",
    "antenna_lon_deg",
    "antenna_alt_m",
    "takeoff_lat_deg",
    "takeoff_lon_deg",
    "hdop",
]
_STATUS_BYTES: Final = ["fix_type", "satellites", "flags", "survey_id", "seq"]
STATUS_COLUMNS: Final = np.dtype(
    [
        *_ROW,
        *[(name, "<f8") for name in _STATUS_FLOATS],
        ("gps_tow_ms", "<u4"),
        *[(name, "u1") for name in _STATUS_BYTES],
    ],
    align=True,
)
SURVEY_COLUMNS: Final = np.dtype(
    [*_ROW, *_OFFSETS, ("survey_id", "<u4"), ("seq", "u1")], align=True
)
ACK_COLUMNS: Final = np.dtype(
    [*_ROW, *[(name, "u1") for name in ("acked_msg_id", "acked_seq", "result", "seq")]],
    align=True,
)
COLUMNS_DTYPE: Final = {
    MSG_TARGETS: TARGETS_COLUMNS,
    MSG_STATUS: STATUS_COLUMNS,
    MSG_SURVEY: SURVEY_COLUMNS,
    MSG_ACK: ACK_COLUMNS,
}

# The payloads as they are on the wire (the struct layouts of protocol.codec).
_WIRE: Final = {
    MSG_TARGETS: np.dtype(
        [
            ("lat", "<f8"),
            ("lon", "<f8"),
            ("d", "<i2", (14,)),
            ("vn", "<i2"),
            ("ve", "<i2"),
            ("hd", "<i2"),
        ]
    ),
    MSG_STATUS: np.dtype(
        [
            ("alat", "<f8"),
            ("alon", "<f8"),
            ("alt", "<f4"),
            ("tlat", "<f8"),
            ("tlon", "<f8"),
            ("tow", "<u4"),
            ("fix", "u1"),
            ("sats", "u1"),
            ("hdop", "<u2"),
            ("flags", "u1"),
            ("sid", "u1"),
        ]
    ),
    MSG_SURVEY: np.dtype([("sid", "<u4"), ("off", "<i4", (16,))]),
    MSG_ACK: np.dtype([("mid", "u1"), ("aseq", "u1"), ("result", "u1"), ("res", "u1")]),
}
for _mid, _dt in _WIRE.items():
    assert _dt.itemsize == PAYLOAD_LEN[_mid]


def float_block(table: Rows, first: str, count: int) -> F8:
    """A (rows, count) float view of ``count`` consecutive float64 fields from ``first``."""
    start = table.dtype.fields[first][1]  # type: ignore[index]
    raw = table.view(np.uint8).reshape(table.size, table.dtype.itemsize)
    block: F8 = raw[:, start : start + 8 * count].view("<f8")
    return block


def _targets(wire: Rows, out: Rows) -> None:
    pts = float_block(out, "lat1_deg", 2 * N_POINTS)
    lat, lon, d = wire["lat"], wire["lon"], wire["d"]
    pts[:, 0] = lat
    pts[:, 1] = lon
    np.divide(d[:, 0::2], 1e7, out=pts[:, 2::2])
    np.divide(d[:, 1::2], 1e7, out=pts[:, 3::2])
    pts[:, 2::2] += lat[:, None]
    pts[:, 3::2] += lon[:, None]
    out["v_north_m_s"] = wire["vn"] / 100.0
    out["v_east_m_s"] = wire["ve"] / 100.0
    raw = wire["hd"]
    heading = raw / 100.0
    off_scale = (raw < -18000) | (raw > 17999)
    if off_scale.any():  # wrapped into [-180, 180) as normalize_heading_deg does
        heading[off_scale] = (heading[off_scale] + 180.0) % 360.0 - 180.0
    out["heading_deg"] = heading


_STATUS_SAME: Final = [
    ("alat", "antenna_lat_deg"),
    ("alon", "antenna_lon_deg"),
    ("alt", "antenna_alt_m"),
    ("tlat", "takeoff_lat_deg"),
    ("tlon", "takeoff_lon_deg"),
    ("tow", "gps_tow_ms"),
    ("fix", "fix_type"),
    ("sats", "satellites"),
    ("flags", "flags"),
    ("sid", "survey_id"),
]


def _status(wire: Rows, out: Rows) -> None:
    for src, dst in _STATUS_SAME:
        out[dst] = wire[src]
    raw = wire["hdop"]
    out["hdop"] = np.where(raw == HDOP_UNKNOWN, np.nan, raw / 100.0)


def _survey(wire: Rows, out: Rows) -> None:
    np.divide(wire["off"], 1000.0, out=float_block(out, "forward1_m", 2 * N_POINTS))
    out["survey_id"] = wire["sid"]


def _ack(wire: Rows, out: Rows) -> None:
    for src, dst in [("mid", "acked_msg_id"), ("aseq", "acked_seq"), ("result", "result")]:
        out[dst] = wire[src]


_DECODERS: Final = {MSG_TARGETS: _targets, MSG_STATUS: _status, MSG_SURVEY: _survey}
_DECODERS[MSG_ACK] = _ack
#: Rows decoded at a time, so each block's temporaries stay in cache.
BLOCK: Final = 1 << 14


def decode_rows(arr: Bytes, starts: Int, index: Int, msg_id: int) -> Rows:
    """The column table of the checked messages of one msg_id whose magics are at ``starts``.

    ``index`` is each one's place in stream order among all the capture's messages.
    """
    table = np.empty(starts.size, dtype=COLUMNS_DTYPE[msg_id])
    if not starts.size:
        return table
    table["index"] = index
    table["offset"] = starts
    table["seq"] = arr[starts + 3]
    windows = np.lib.stride_tricks.sliding_window_view(arr, PAYLOAD_LEN[msg_id])
    decode = _DECODERS[msg_id]
    for at in range(0, starts.size, BLOCK):
        block = starts[at : at + BLOCK]
        wire = np.ascontiguousarray(windows[block + 5]).view(_WIRE[msg_id]).reshape(-1)
        decode(wire, table[at : at + BLOCK])
    return table


def decode_tables(arr: Bytes, starts: Int, mids: Bytes) -> dict[int, Rows]:
    """All four column tables of the checked messages at ``starts`` (sorted), ``mids`` theirs."""
    tables: dict[int, Rows] = {}
    for msg_id, dtype in COLUMNS_DTYPE.items():
        where = np.flatnonzero(mids == msg_id)
        if where.size == starts.size:  # one type only: no gathers needed
            where = np.arange(starts.size, dtype=np.int64)
            tables[msg_id] = decode_rows(arr, starts, where, msg_id)
        elif where.size:
            tables[msg_id] = decode_rows(arr, starts[where], where, msg_id)
        else:
            tables[msg_id] = np.empty(0, dtype=dtype)
    return tables
