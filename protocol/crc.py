"""CRC-16/CCITT-FALSE: polynomial 0x1021, initial 0xFFFF, no reflection, no final xor.

The catalogue also calls it CRC-16/IBM-3740. ``fastcrc`` (which pymavlink already depends on)
computes it three times faster than ``binascii.crc_hqx`` for a 53-byte message; without it,
the standard library's is used.
"""

from __future__ import annotations

import binascii
from collections.abc import Callable

Buffer = bytes | bytearray | memoryview


def _stdlib_crc16(data: Buffer) -> int:
    return binascii.crc_hqx(data, 0xFFFF)


def _fastest() -> Callable[[Buffer], int]:
    try:
        from fastcrc.crc16 import ibm_3740
    except ImportError:  # pragma: no cover - fastcrc comes with pymavlink
        return _stdlib_crc16
    return ibm_3740


#: The fastest implementation at hand: ``CRC16(data) -> int``.
CRC16: Callable[[Buffer], int] = _fastest()


def crc16_ccitt_false(data: Buffer) -> int:
    """The envelope's CRC; ``crc16_ccitt_false(b"123456789") == 0x29B1``."""
    return CRC16(data)
