"""Message values in bulk from the payloads of checked messages (for protocol.capture).

Fields are read through structured dtypes that mirror the struct layouts in protocol.codec,
and every float is the same single IEEE operation the streaming decoder does (lat1 + d / 1e7,
raw / 100.0, raw / 1000.0), so both decoders give identical values, bit for bit.
"""

from __future__ import annotations

import gc
from collections.abc import Callable
from typing import Final

import numpy as np
import numpy.typing as npt

from protocol.codec import HDOP_UNKNOWN, normalize_heading_deg
from protocol.fastnew import build_many
from protocol.messages import (
    MSG_ACK,
    MSG_STATUS,
    MSG_SURVEY,
    MSG_TARGETS,
    N_POINTS,
    PAYLOAD_LEN,
    Ack,
    Message,
    Status,
    Survey,
    Targets,
)

Int = npt.NDArray[np.int64]
BLOCK: Final = 2048
Bytes = npt.NDArray[np.uint8]
Rows = npt.NDArray[np.void]

TARGETS_DTYPE: Final = np.dtype(
    [
        ("lat", "<f8"),
        ("lon", "<f8"),
        ("d", "<i2", (14,)),
        ("vn", "<i2"),
        ("ve", "<i2"),
        ("hd", "<i2"),
    ]
)
STATUS_DTYPE: Final = np.dtype(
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
)
SURVEY_DTYPE: Final = np.dtype([("sid", "<u4"), ("off", "<i4", (16,))])
ACK_DTYPE: Final = np.dtype([("mid", "u1"), ("aseq", "u1"), ("result", "u1"), ("res", "u1")])
_DTYPES: Final = {MSG_TARGETS: TARGETS_DTYPE, MSG_STATUS: STATUS_DTYPE}
_DTYPES.update({MSG_SURVEY: SURVEY_DTYPE, MSG_ACK: ACK_DTYPE})
for _mid, _dt in _DTYPES.items():
    assert _dt.itemsize == PAYLOAD_LEN[_mid]


def _pairs_of_eight(values: npt.NDArray[np.float64]) -> list[tuple[tuple[float, float], ...]]:
    """(K, 16) floats -> K tuples of eight (a, b) pairs."""
    it = iter(values.ravel().tolist())
    pairs = zip(it, it, strict=False)
    return list(zip(*[pairs] * N_POINTS, strict=False))


def _targets(rec: Rows, seqs: list[int]) -> list[Targets]:
    lat, lon, d = rec["lat"], rec["lon"], rec["d"]
    pts = np.empty((lat.size, 16), dtype=np.float64)
    pts[:, 0] = lat
    pts[:, 1] = lon
    pts[:, 2::2] = lat[:, None] + d[:, 0::2] / 1e7
    pts[:, 3::2] = lon[:, None] + d[:, 1::2] / 1e7
    raw_hd = rec["hd"]
    heading = (raw_hd / 100.0).tolist()
    for k in np.flatnonzero((raw_hd < -18000) | (raw_hd > 17999)).tolist():
        heading[k] = normalize_heading_deg(heading[k])
    columns = [
        _pairs_of_eight(pts),
        (rec["vn"] / 100.0).tolist(),
        (rec["ve"] / 100.0).tolist(),
        heading,
        seqs,
    ]
    return build_many(Targets, columns, len(seqs))


def _status(rec: Rows, seqs: list[int]) -> list[Status]:
    raw_hdop = rec["hdop"]
    hdop: list[float | None] = (raw_hdop / 100.0).tolist()
    for k in np.flatnonzero(raw_hdop == HDOP_UNKNOWN).tolist():
        hdop[k] = None
    names = ("alat", "alon", "alt", "tlat", "tlon", "tow", "fix", "sats")
    columns: list[list[object]] = [rec[name].tolist() for name in names]
    columns += [hdop, rec["flags"].tolist(), rec["sid"].tolist(), seqs]  # type: ignore[list-item]
    return build_many(Status, columns, len(seqs))


def _survey(rec: Rows, seqs: list[int]) -> list[Survey]:
    offsets = _pairs_of_eight(rec["off"] / 1000.0)
    return build_many(Survey, [rec["sid"].tolist(), offsets, seqs], len(seqs))


def _ack(rec: Rows, seqs: list[int]) -> list[Ack]:
    columns = [rec["mid"].tolist(), rec["aseq"].tolist(), rec["result"].tolist(), seqs]
    return build_many(Ack, columns, len(seqs))


_BUILDERS: Final[
    dict[int, Callable[[Rows, list[int]], list[Targets] | list[Status] | list[Survey] | list[Ack]]]
] = {
    MSG_TARGETS: _targets,
    MSG_STATUS: _status,
    MSG_SURVEY: _survey,
    MSG_ACK: _ack,
}


def _group(arr: Bytes, starts: Int, msg_id: int) -> list[Message]:
    plen = PAYLOAD_LEN[msg_id]
    windows = np.lib.stride_tricks.sliding_window_view(arr, plen)
    build = _BUILDERS[msg_id]
    out: list[Message] = []
    # In blocks, so the temporary lists stay in cache while the values are built.
    for at in range(0, starts.size, BLOCK):
        block = starts[at : at + BLOCK]
        rec = np.ascontiguousarray(windows[block + 5]).view(_DTYPES[msg_id]).reshape(-1)
        out += build(rec, arr[block + 3].tolist())
    return out


def build_messages(arr: Bytes, starts: Int, mids: Bytes) -> list[Message]:
    """The messages at ``starts`` (sorted, CRC-checked), in order; ``mids`` their msg_ids."""
    # Many new tuples at once would trigger the cyclic collector over and over for nothing:
    # none of them can be part of a cycle.
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        present = [m for m in _BUILDERS if np.any(mids == m)]
        if len(present) <= 1:
            return _group(arr, starts, present[0]) if present else []
        out = np.empty(starts.size, dtype=object)
        for msg_id in present:
            where = np.flatnonzero(mids == msg_id)
            group = np.empty(where.size, dtype=object)
            group[:] = _group(arr, starts[where], msg_id)
            out[where] = group
        result: list[Message] = out.tolist()
        return result
    finally:
        if was_enabled:
            gc.enable()
