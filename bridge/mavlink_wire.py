"""Packing MAVLink messages without ``MAVLink.send``: the sequence number must still advance."""

from __future__ import annotations

from typing import Any


def pack_next(msg: Any, mav: Any) -> bytes:
    """``msg`` packed with ``mav``'s sequence number, which then advances, as ``send`` does.

    pymavlink's ``pack`` alone stamps every message with the same ``mav.seq``; a receiver then
    counts 255 lost messages between each two (MAVLink loss is read from the sequence).
    """
    buf: bytes = msg.pack(mav)
    mav.seq = (mav.seq + 1) % 256
    return buf
