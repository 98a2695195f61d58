"""The whole-capture decoder: a finite capture in memory to messages and counts, with numpy.

It gives exactly what ``Decoder().feed(data)`` followed by ``finish()`` gives, message for
message and count for count, on any input, many times faster (for replay and import, which
should take the columns):

1. every candidate magic ``EB 90`` is found at once (two byte compares over the capture);
2. each candidate is judged on its own bytes, column-wise across all candidates: a bad header
   (msg_id unknown, or len not the one msg_id needs), truncated (it runs past the end of the
   capture, the magic alone at the very end included), a CRC error, or valid. The CRCs are
   computed for all candidates of one msg_id together (protocol.crc_numpy);
3. one pass resolves overlaps as the streaming receiver does: a valid candidate that starts
   inside a message already yielded is never searched, any other valid one is yielded and
   consumes its bytes, and a rejected candidate counts only if no yielded message covers it;
4. every field is decoded with whole-column operations into one structured array per message
   type (protocol.columns, ``decode_capture_columns``); message objects are built from those
   columns only when asked for (protocol.capture_build, ``decode_capture``);
5. the rows whose values the receiver refuses (protocol.messages) leave the tables, counted and
   described as the streaming receiver does (protocol.capture_check).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt

from protocol.capture_build import build_messages
from protocol.capture_check import judge_tables
from protocol.capture_columns import CaptureColumns
from protocol.codec import OVERHEAD
from protocol.columns import Rows, decode_tables
from protocol.crc_numpy import INIT, crc16_ok_at, crc_after_byte
from protocol.messages import INVALID_KEPT, NAMES, PAYLOAD_LEN, Message
from protocol.stats import DecoderStats

Int = npt.NDArray[np.int64]
Bytes = npt.NDArray[np.uint8]

_SIZE: Final = np.zeros(256, dtype=np.int64)
_HEADER_SIZE: Final = np.zeros(1 << 16, dtype=np.int64)
for _mid, _plen in PAYLOAD_LEN.items():
    _SIZE[_mid] = _plen + OVERHEAD
    _HEADER_SIZE[_mid | _plen << 8] = _plen + OVERHEAD

# What each candidate turned out to be.
VALID: Final = 0
BAD_HEADER: Final = 1
CRC_ERROR: Final = 2
TRUNCATED: Final = 3


def find_magics(arr: Bytes) -> Int:
    """Offsets of every ``EB 90`` pair, ascending."""
    if arr.size < 2:
        return np.zeros(0, dtype=np.int64)
    pair = arr[:-1] == 0xEB
    pair &= arr[1:] == 0x90
    return np.flatnonzero(pair).astype(np.int64)


def classify(arr: Bytes, cand: Int) -> tuple[npt.NDArray[np.int8], Int]:
    """Each candidate's verdict (VALID, BAD_HEADER, CRC_ERROR, TRUNCATED) and claimed size."""
    n = arr.size
    last = n - 1
    mid = arr[np.minimum(cand + 2, last)].astype(np.int64)
    length = arr[np.minimum(cand + 4, last)].astype(np.int64)
    has_mid = cand + 2 < n
    has_len = cand + 4 < n
    size = np.where(has_len, _HEADER_SIZE[mid | length << 8], _SIZE[mid])
    verdict = np.full(cand.size, TRUNCATED, dtype=np.int8)
    verdict[has_mid & (size == 0)] = BAD_HEADER
    complete = has_len & (size > 0) & (cand + size <= n)
    verdict[complete] = CRC_ERROR
    for msg_id, plen in PAYLOAD_LEN.items():
        group = np.flatnonzero(complete & (mid == msg_id))
        if group.size:
            ok = _crc_ok(arr, cand[group], plen, msg_id)
            verdict[group[ok]] = VALID
    return verdict, size


def _crc_ok(arr: Bytes, starts: Int, plen: int, msg_id: int) -> npt.NDArray[np.bool_]:
    # The CRC covers msg_id, seq, len, payload: an odd count. msg_id is the same for the whole
    # group, so it is folded into the initial value and the rows start at seq.
    return crc16_ok_at(arr, starts + 3, plen + 2, crc_after_byte(INIT, msg_id))


def resolve(starts: Int, ends: Int) -> npt.NDArray[np.bool_]:
    """Which valid candidates are yielded: each one not starting inside the last one yielded."""
    keep = np.ones(starts.size, dtype=np.bool_)
    if starts.size < 2 or bool(np.all(starts[1:] >= ends[:-1])):
        return keep
    end = -1
    for k, (s, e) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        if s < end:
            keep[k] = False
        else:
            end = e
    return keep


def covered(points: Int, starts: Int, ends: Int) -> npt.NDArray[np.bool_]:
    """Which points lie inside one of the sorted, disjoint [start, end) ranges."""
    if starts.size == 0:
        return np.zeros(points.size, dtype=np.bool_)
    j = np.searchsorted(starts, points, side="right") - 1
    inside: npt.NDArray[np.bool_] = (j >= 0) & (points < ends[np.maximum(j, 0)])
    return inside


@dataclass(frozen=True, slots=True)
class Scan:
    """What one pass over a buffer found: the messages and counts up to ``consumed``."""

    messages: list[Message]
    tables: dict[int, Rows]  # the yielded messages' columns (protocol.columns), by msg_id
    by_id: Int  # messages yielded per msg_id, 256 entries
    invalid_by_id: Int  # messages refused for their values per msg_id, 256 entries
    invalid: list[str]  # one line per refused message, in stream order
    bad_headers: int
    crc_errors: int
    truncated: int
    bytes_discarded: int
    consumed: int  # bytes settled; a streaming receiver keeps the rest for the next feed
    first_seq: int | None  # seqs of every message whose CRC is good, refused ones too
    last_seq: int | None
    inner_gaps: int  # sequence gaps between the messages of this pass


def scan(arr: Bytes, final: bool, build: bool = True) -> Scan:
    """Decode a buffer at once. ``final``: the input ends here (the truncated rule).

    ``build=False`` checks, decodes into columns and counts everything but builds no message
    values (the messages list is empty; ``tables`` and ``by_id`` hold them).

    Not final, the pass stops, as the streaming receiver waits, at the first candidate that
    needs bytes not yet seen (counted as truncated only when final), or before a last 0xEB
    that may be the first half of a magic; what lies from there on is not settled.
    """
    n = arr.size
    cand = find_magics(arr)
    verdict, size = classify(arr, cand)
    valid = verdict == VALID
    starts = cand[valid]
    ends = starts + size[valid]
    keep = resolve(starts, ends)
    starts, ends = starts[keep], ends[keep]
    rejected_at = cand[~valid]
    counted_at = ~covered(rejected_at, starts, ends)
    rejected_at, counted = rejected_at[counted_at], verdict[~valid][counted_at]
    stop = n
    if not final:
        waiting = np.flatnonzero(counted == TRUNCATED)
        if waiting.size:
            stop = int(rejected_at[waiting[0]])
        elif n and arr[n - 1] == 0xEB and not (ends.size and ends[-1] == n):
            stop = n - 1
        counted = counted[rejected_at < stop]
        mine = starts < stop
        starts, ends = starts[mine], ends[mine]
    seqs = arr[starts + 3].astype(np.int64)
    mids = arr[starts + 2]
    judged = judge_tables(*decode_tables(arr, starts, mids))
    invalid_by_id = np.zeros(256, dtype=np.int64)
    for msg_id, count in judged.refused.items():
        invalid_by_id[msg_id] = count
    yielded = starts.size - len(judged.notes)
    return Scan(
        messages=build_messages(judged.tables, 0, yielded) if build else [],
        tables=judged.tables,
        by_id=np.bincount(mids, minlength=256) - invalid_by_id,
        invalid_by_id=invalid_by_id,
        invalid=judged.notes,
        bad_headers=int(np.count_nonzero(counted == BAD_HEADER)),
        crc_errors=int(np.count_nonzero(counted == CRC_ERROR)),
        truncated=int(np.count_nonzero(counted == TRUNCATED)),
        bytes_discarded=int(stop - (ends - starts).sum()) + judged.refused_bytes,
        consumed=stop,
        first_seq=int(seqs[0]) if seqs.size else None,
        last_seq=int(seqs[-1]) if seqs.size else None,
        inner_gaps=int(((seqs[1:] - seqs[:-1] - 1) & 0xFF).sum()),
    )


def scan_buffer(buf: bytearray, offset: int, final: bool) -> Scan:
    """:func:`scan` over ``buf[offset:]``, without a copy; holds no view of ``buf`` after."""
    return scan(np.frombuffer(buf, dtype=np.uint8, offset=offset), final)


def add_scan(stats: DecoderStats, result: Scan, last_seq: int | None) -> int | None:
    """Fold a pass into a link's counts, after a message whose seq was ``last_seq``."""
    for msg_id, name in NAMES.items():
        stats.messages[name] += int(result.by_id[msg_id])
        stats.invalid[name] += int(result.invalid_by_id[msg_id])
    stats.bad_headers += result.bad_headers
    stats.crc_errors += result.crc_errors
    stats.truncated += result.truncated
    stats.bytes_discarded += result.bytes_discarded
    stats.seq_gaps += result.inner_gaps
    if result.first_seq is None:
        return last_seq
    if last_seq is not None:
        stats.seq_gaps += (result.first_seq - last_seq - 1) & 0xFF
    return result.last_seq


def decode_capture_columns(data: bytes | bytearray | memoryview) -> CaptureColumns:
    """A finite capture decoded into column tables (protocol.columns), and its counts.

    Every field of every message is decoded with whole-column numpy operations; no message
    object is made until the result is indexed, iterated or asked for ``messages()``. The
    messages refused for their values are not in the tables; ``invalid`` describes the
    newest ``INVALID_KEPT`` of them, as a streaming Decoder's ``take_invalid()`` would.
    """
    arr: Bytes = np.frombuffer(data, dtype=np.uint8)
    stats = DecoderStats()
    stats.bytes_in = arr.size
    result = scan(arr, final=True, build=False)
    add_scan(stats, result, None)
    notes = tuple(result.invalid[-INVALID_KEPT:])
    return CaptureColumns.from_tables(result.tables, stats, notes)


def decode_capture(data: bytes | bytearray | memoryview) -> tuple[list[Message], DecoderStats]:
    """All the messages of a finite capture, in order, and the receiver's counts."""
    columns = decode_capture_columns(data)
    return columns.messages(), columns.stats


def count_capture(data: bytes | bytearray | memoryview) -> DecoderStats:
    """The counts :func:`decode_capture` gives, without building the messages (faster).

    The values are still decoded, into columns: the receiver counts a message only once it
    has judged its values.
    """
    return decode_capture_columns(data).stats
