"""CRC-16/CCITT-FALSE: polynomial 0x1021, initial 0xFFFF, no reflection, no final xor."""

from __future__ import annotations

import binascii


def crc16_ccitt_false(data: bytes | bytearray | memoryview) -> int:
    """The envelope's CRC; ``crc16_ccitt_false(b"123456789") == 0x29B1``."""
    return binascii.crc_hqx(data, 0xFFFF)
