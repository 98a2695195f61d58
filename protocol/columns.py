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

Decoding a table also marks the rows whose values must be judged (protocol.messages): a cheap
whole-column test that no refused message passes. protocol.capture judges those rows and
drops the refused ones before anyone sees the tables.
"""

from __future__ import annotations

from typing import Final

import numpy as np
import numpy.typing as npt

from protocol.codec import HDOP_UNKNOWN
from protocol.messages import (
    LAT_SAFE_DEG,
    LON_SAFE_DEG,
    MAX_ACK_RESULT,
    MAX_ALT_M,
    MAX_FIX_TYPE,
    MAX_SPEED_SQ,
    MAX_SURVEY_REACH_M,
    MIN_ALT_M,
    MSG_ACK,
    MSG_STATUS,
    MSG_SURVEY,
    MSG_TARGETS,
    N_POINTS,
    PAYLOAD_LEN,
    WEEK_MS,
)

Int = npt.NDArray[np.int64]
Bytes = npt.NDArray[np.uint8]
Rows = npt.NDArray[np.void]
F8 = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]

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


_TARGETS_FLOATS: Final = 2 * N_POINTS + 3  # the points, v_north, v_east, heading
_names = TARGETS_COLUMNS.names or ()
_first = _names.index("lat1_deg")
assert all(
    TARGETS_COLUMNS.fields[n][1] == TARGETS_COLUMNS.fields["lat1_deg"][1] + 8 * k  # type: ignore[index]
    for k, n in enumerate(_names[_first : _first + _TARGETS_FLOATS])
), "the TARGETS float columns must be consecutive"


def _targets(payloads: Bytes, out: Rows) -> Mask:
    # Worked field-major (a row per field: long contiguous loops), then written into the
    # row-major table in one transposed copy; field-by-field writes into its 176-byte rows
    # would cost three times as much.
    fields = np.empty((_TARGETS_FLOATS, payloads.shape[0]), dtype=np.float64)
    fields[:2] = payloads[:, :16].copy().view("<f8").T  # lat1, lon1
    fields[2:] = payloads.view("<i2")[:, 8:25].T  # 14 deltas, vn, ve, hd
    lat, lon = fields[0], fields[1]
    # Rows to judge (protocol.messages): point 1 near a pole or the antimeridian (as in the
    # byte loop's quick test), or speed or heading breaking its rule.
    suspect: Mask = ~((np.abs(lat) <= LAT_SAFE_DEG) & (np.abs(lon) <= LON_SAFE_DEG))
    deltas = fields[2 : 2 * N_POINTS]
    np.divide(deltas, 1e7, out=deltas)
    deltas[0::2] += lat
    deltas[1::2] += lon
    centi = fields[2 * N_POINTS :]
    np.divide(centi, 100.0, out=centi)
    vn, ve, heading = centi
    suspect |= ~(vn * vn + ve * ve <= MAX_SPEED_SQ)
    suspect |= ~((heading >= -180.0) & (heading < 180.0))  # raw off -18000..17999
    float_block(out, "lat1_deg", _TARGETS_FLOATS)[...] = fields.T
    return suspect


def _in(values: npt.NDArray[np.float64], lo: float, hi: float) -> Mask:
    inside: Mask = (values >= lo) & (values <= hi)  # False for NaN
    return inside


def _wire(payloads: Bytes, msg_id: int) -> Rows:
    wire: Rows = payloads.view(_WIRE[msg_id]).reshape(-1)
    return wire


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


def _status(payloads: Bytes, out: Rows) -> Mask:
    wire = _wire(payloads, MSG_STATUS)
    for src, dst in _STATUS_SAME:
        out[dst] = wire[src]
    raw = wire["hdop"]
    out["hdop"] = np.where(raw == HDOP_UNKNOWN, np.nan, raw / 100.0)
    ok = _in(out["antenna_alt_m"], MIN_ALT_M, MAX_ALT_M)
    for name in ("antenna", "takeoff"):
        ok &= _in(out[f"{name}_lat_deg"], -90.0, 90.0) & _in(out[f"{name}_lon_deg"], -180.0, 180.0)
    ok &= (out["fix_type"] <= MAX_FIX_TYPE) & (out["gps_tow_ms"] < WEEK_MS)
    return ~ok


def _survey(payloads: Bytes, out: Rows) -> Mask:
    wire = _wire(payloads, MSG_SURVEY)
    offsets = float_block(out, "forward1_m", 2 * N_POINTS)
    np.divide(wire["off"], 1000.0, out=offsets)
    out["survey_id"] = wire["sid"]
    forward, right = offsets[:, 0::2], offsets[:, 1::2]
    reach_sq = MAX_SURVEY_REACH_M * MAX_SURVEY_REACH_M
    inside: Mask = forward * forward + right * right <= reach_sq
    suspect: Mask = ~np.all(inside, axis=1)
    return suspect


def _ack(payloads: Bytes, out: Rows) -> Mask:
    wire = _wire(payloads, MSG_ACK)
    for src, dst in [("mid", "acked_msg_id"), ("aseq", "acked_seq"), ("result", "result")]:
        out[dst] = wire[src]
    suspect: Mask = wire["result"] > MAX_ACK_RESULT
    return suspect


_DECODERS: Final = {MSG_TARGETS: _targets, MSG_STATUS: _status, MSG_SURVEY: _survey}
_DECODERS[MSG_ACK] = _ack
#: Rows decoded at a time, so each block's temporaries stay in cache.
BLOCK: Final = 4096


def decode_rows(arr: Bytes, starts: Int, index: Int, msg_id: int) -> tuple[Rows, Mask]:
    """The column table of the checked messages of one msg_id whose magics are at ``starts``.

    ``index`` is each one's place in stream order among all the capture's messages. The mask
    marks the rows whose values must be judged (protocol.messages; a superset of the refused).
    """
    table = np.empty(starts.size, dtype=COLUMNS_DTYPE[msg_id])
    suspect = np.zeros(starts.size, dtype=np.bool_)
    if not starts.size:
        return table, suspect
    plen = PAYLOAD_LEN[msg_id]
    windows = np.lib.stride_tricks.sliding_window_view(arr, plen)
    decode = _DECODERS[msg_id]
    for at in range(0, starts.size, BLOCK):
        block = starts[at : at + BLOCK]
        part = table[at : at + BLOCK]
        part["index"] = index[at : at + BLOCK]
        part["offset"] = block
        part["seq"] = arr[block + 3]
        suspect[at : at + BLOCK] = decode(windows[block + 5], part)
    return table, suspect


def decode_tables(arr: Bytes, starts: Int, mids: Bytes) -> tuple[dict[int, Rows], dict[int, Mask]]:
    """All four column tables of the checked messages at ``starts`` (sorted), ``mids`` theirs,
    and each table's rows to judge (see :func:`decode_rows`)."""
    tables: dict[int, Rows] = {}
    suspects: dict[int, Mask] = {}
    for msg_id, dtype in COLUMNS_DTYPE.items():
        where = np.flatnonzero(mids == msg_id)
        if where.size == starts.size:  # one type only: no gathers needed
            where = np.arange(starts.size, dtype=np.int64)
            tables[msg_id], suspects[msg_id] = decode_rows(arr, starts, where, msg_id)
        elif where.size:
            tables[msg_id], suspects[msg_id] = decode_rows(arr, starts[where], where, msg_id)
        else:
            tables[msg_id] = np.empty(0, dtype=dtype)
            suspects[msg_id] = np.zeros(0, dtype=np.bool_)
    return tables, suspects


def as_lists(table: Rows) -> dict[str, list[object]]:
    """Each column as a list of Python values (for database rows); NaN ``hdop`` is None."""
    out: dict[str, list[object]] = {}
    for name in table.dtype.names or ():
        values: list[object] = table[name].tolist()
        if name == "hdop":
            for k in np.flatnonzero(np.isnan(table[name])).tolist():
                values[k] = None
        out[name] = values
    return out
