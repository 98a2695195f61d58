"""Message objects from the column tables of protocol.columns, in stream order.

The values are the tables' floats and integers as they are (``tolist``), so they are the
streaming decoder's, bit for bit; ``hdop`` NaN becomes None. The objects are built in bulk,
a field at a time for all of them, without the dataclass ``__init__`` (protocol.messages).
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Mapping
from dataclasses import fields
from typing import Final

import numpy as np
import numpy.typing as npt

from protocol.columns import Rows, float_block
from protocol.messages import (
    MSG_ACK,
    MSG_STATUS,
    MSG_SURVEY,
    MSG_TARGETS,
    N_POINTS,
    Ack,
    Message,
    Status,
    Survey,
    Targets,
    build_many,
)

_STATUS_FIELDS: Final = [f.name for f in fields(Status)]


def _pairs_of_eight(values: npt.NDArray[np.float64]) -> list[tuple[tuple[float, float], ...]]:
    """(K, 16) floats -> K tuples of eight (a, b) pairs."""
    it = iter(values.ravel().tolist())
    pairs = zip(it, it, strict=False)
    return list(zip(*[pairs] * N_POINTS, strict=False))


def _targets(rows: Rows) -> list[Targets]:
    columns = [
        _pairs_of_eight(float_block(rows, "lat1_deg", 2 * N_POINTS)),
        rows["v_north_m_s"].tolist(),
        rows["v_east_m_s"].tolist(),
        rows["heading_deg"].tolist(),
        rows["seq"].tolist(),
    ]
    return build_many(Targets, columns, rows.size)


def _status(rows: Rows) -> list[Status]:
    raw_hdop = rows["hdop"]
    hdop: list[float | None] = raw_hdop.tolist()
    for k in np.flatnonzero(np.isnan(raw_hdop)).tolist():
        hdop[k] = None
    columns = [hdop if name == "hdop" else rows[name].tolist() for name in _STATUS_FIELDS]
    return build_many(Status, columns, rows.size)


def _survey(rows: Rows) -> list[Survey]:
    offsets = _pairs_of_eight(float_block(rows, "forward1_m", 2 * N_POINTS))
    return build_many(
        Survey, [rows["survey_id"].tolist(), offsets, rows["seq"].tolist()], rows.size
    )


def _ack(rows: Rows) -> list[Ack]:
    names = ("acked_msg_id", "acked_seq", "result", "seq")
    return build_many(Ack, [rows[name].tolist() for name in names], rows.size)


_BUILDERS: Final[
    dict[int, Callable[[Rows], list[Targets] | list[Status] | list[Survey] | list[Ack]]]
] = {
    MSG_TARGETS: _targets,
    MSG_STATUS: _status,
    MSG_SURVEY: _survey,
    MSG_ACK: _ack,
}
#: Rows built at a time, so the temporary lists stay in cache while the values are built.
BLOCK: Final = 2048


def _rows_between(rows: Rows, start: int, stop: int) -> Rows:
    """The rows whose stream index is in [start, stop) (the index column is ascending)."""
    lo, hi = np.searchsorted(rows["index"], [start, stop]).tolist()
    part: Rows = rows[lo:hi]
    return part


def build_rows(msg_id: int, rows: Rows) -> list[Message]:
    """The messages of some rows of one msg_id's table, in the rows' order."""
    build = _BUILDERS[msg_id]
    out: list[Message] = []
    for at in range(0, rows.size, BLOCK):
        out += build(rows[at : at + BLOCK])
    return out


def build_messages(tables: Mapping[int, Rows], start: int, stop: int) -> list[Message]:
    """The messages of stream indices [start, stop), in order, from the column tables."""
    # Many new tuples at once would trigger the cyclic collector over and over for nothing:
    # none of them can be part of a cycle.
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        parts = {m: _rows_between(rows, start, stop) for m, rows in tables.items()}
        present = [m for m, rows in parts.items() if rows.size]
        if len(present) <= 1:
            return build_rows(present[0], parts[present[0]]) if present else []
        out = np.empty(sum(parts[m].size for m in present), dtype=object)
        for msg_id in present:
            rows = parts[msg_id]
            group = np.empty(rows.size, dtype=object)
            group[:] = build_rows(msg_id, rows)
            out[rows["index"] - start] = group
        result: list[Message] = out.tolist()
        return result
    finally:
        if was_enabled:
            gc.enable()
