"""CRC-16/CCITT-FALSE over many fixed-length rows at once, with numpy.

Table driven, two bytes per step: for a 16-bit CRC without reflection, feeding the bytes b0 b1
to a register c leaves ``T16[c ^ (b0 << 8 | b1)]``, where ``T16[v]`` is the register after
feeding two zero bytes to ``v``. So a row of L bytes costs L/2 gathers from a 128 KiB table,
done column by column across all rows together.
"""

from __future__ import annotations

from typing import Final

import numpy as np
import numpy.typing as npt

POLY: Final = 0x1021
INIT: Final = 0xFFFF


def _byte_table() -> npt.NDArray[np.uint32]:
    crc = np.arange(256, dtype=np.uint32) << 8
    for _ in range(8):
        crc = np.where(crc & 0x8000, (crc << 1) ^ POLY, crc << 1) & 0xFFFF
    return crc.astype(np.uint32)


def _word_table(t8: npt.NDArray[np.uint32]) -> npt.NDArray[np.uint32]:
    v = np.arange(1 << 16, dtype=np.uint32)
    c1: npt.NDArray[np.uint32] = ((v << 8) & 0xFFFF) ^ t8[v >> 8]
    c2: npt.NDArray[np.uint32] = ((c1 << 8) & 0xFFFF) ^ t8[c1 >> 8]
    return c2


T8: Final = _byte_table()
T16: Final = _word_table(T8).astype(np.uint16)
#: Rows per block: the block's columns stay in cache while the table is walked (8192 measured
#: fastest here, against 2048 to 32768).
BLOCK: Final = 1 << 13


def crc_after_byte(crc: int, byte: int) -> int:
    """The register after feeding one byte (the scalar step, for a row's odd first byte)."""
    return ((crc << 8) & 0xFFFF) ^ int(T8[((crc >> 8) ^ byte) & 0xFF])


def _crc_block(block: npt.NDArray[np.uint8], init: int) -> npt.NDArray[np.uint16]:
    columns = block.view(">u2").T.astype(np.uint16)
    crc = np.full(len(block), init, dtype=np.uint16)
    for column in columns:
        np.bitwise_xor(crc, column, out=crc)
        crc = T16.take(crc)  # take: cheaper than T16[crc] indexing
    return crc


def crc16_rows(rows: npt.NDArray[np.uint8], init: int = INIT) -> npt.NDArray[np.uint16]:
    """The CRC of each row of a (K, L) uint8 array with L even, every row started at ``init``."""
    k, length = rows.shape
    if length % 2:
        raise ValueError(f"rows of {length} bytes: the two-byte step needs an even length")
    out = np.empty(k, dtype=np.uint16)
    for start in range(0, k, BLOCK):
        out[start : start + BLOCK] = _crc_block(
            np.ascontiguousarray(rows[start : start + BLOCK]), init
        )
    return out


def crc16_ok_at(
    data: npt.NDArray[np.uint8], starts: npt.NDArray[np.int64], length: int, init: int = INIT
) -> npt.NDArray[np.bool_]:
    """Whether ``data[s : s + length]`` (L even) is followed by its CRC, little-endian, for
    each s in ``starts``; the bytes are gathered a block at a time, so they stay in cache."""
    if length % 2:
        raise ValueError(f"rows of {length} bytes: the two-byte step needs an even length")
    windows = np.lib.stride_tricks.sliding_window_view(data, length + 2)
    ok = np.empty(starts.size, dtype=np.bool_)
    for start in range(0, starts.size, BLOCK):
        block = windows[starts[start : start + BLOCK]]
        stored = block[:, length:].copy().view("<u2").reshape(-1)
        ok[start : start + BLOCK] = _crc_block(block[:, :length], init) == stored
    return ok
