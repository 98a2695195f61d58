"""The whole-capture decoder's value check: the refused rows out of the column tables.

protocol.columns marks, while it decodes, the rows whose values must be judged (a superset
of the refused ones, found with whole-column tests). Here each of those rows becomes its
message and is judged by protocol.messages.check, the very function the streaming decoder
asks, on the very floats: so both decoders refuse the same messages. The refused rows leave
the tables and the others' stream ``index`` closes up over them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from protocol.capture_build import build_rows
from protocol.codec import wire_size
from protocol.columns import Mask, Rows
from protocol.messages import check


@dataclass(frozen=True, slots=True)
class Judged:
    """The tables without their refused rows, and what was refused."""

    tables: dict[int, Rows]
    refused: dict[int, int] = field(default_factory=dict)  # by msg_id
    notes: list[str] = field(default_factory=list)  # one per refused message, stream order

    @property
    def refused_bytes(self) -> int:
        return sum(wire_size(mid) * n for mid, n in self.refused.items())


def _refused_rows(msg_id: int, table: Rows, suspect: Mask) -> list[tuple[int, int, str]]:
    """(stream index, row, description) of each refused row of one table."""
    rows = np.flatnonzero(suspect)
    out: list[tuple[int, int, str]] = []
    if not rows.size:
        return out
    indices = table["index"][rows].tolist()
    for index, row, m in zip(indices, rows.tolist(), build_rows(msg_id, table[rows]), strict=True):
        wrong = check(m)
        if wrong is not None:
            out.append((index, row, wrong.describe(m)))
    return out


def judge_tables(tables: dict[int, Rows], suspects: dict[int, Mask]) -> Judged:
    """Judge the marked rows; drop the refused ones and renumber the rest (stream order)."""
    found = {mid: _refused_rows(mid, t, suspects[mid]) for mid, t in tables.items()}
    found = {mid: rows for mid, rows in found.items() if rows}
    if not found:
        return Judged(tables)
    every = sorted(entry for rows in found.values() for entry in rows)
    gone = np.array([index for index, _, _ in every], dtype=np.int64)
    out: dict[int, Rows] = {}
    for mid, table in tables.items():
        if mid in found:
            table = np.delete(table, [row for _, row, _ in found[mid]])
        if table.size:
            table["index"] -= np.searchsorted(gone, table["index"])
        out[mid] = table
    refused = {mid: len(rows) for mid, rows in found.items()}
    return Judged(out, refused, [note for _, _, note in every])
