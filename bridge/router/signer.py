"""A link's own MAVLink 2 signature on frames the router forwards to it.

Each link the router writes to carries its own signing: the vehicle link the pilot's key
(``--signing-key``), each endpoint its ``key=`` (or none). A frame forwarded to a signed link
is signed again with that link's key: ``FrameSigner(key, link_id).sign(frame, now_unix_s)``
takes the frame as it came (MAVLink 1, unsigned MAVLink 2, or signed with another key), keeps
its header (sequence, system, component) and payload, sets the signed flag, recomputes the
CRC (which covers the flags) and appends a signature block: the link id, a timestamp in 10 us
units since 2015-01-01 that never goes back (the wall clock, or one more than the last), and
the first six bytes of SHA-256 over the key and the frame (MAVLink's signing). A MAVLink 1
frame becomes MAVLink 2 (the same payload: MAVLink 2 reads a short payload as zeros). A frame
that is not whole returns None. A frame to an unsigned link goes as it came.
"""

from __future__ import annotations

import hashlib
import struct
from typing import Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.signing import KEY_BYTES, KeyError_, signing_timestamp_now

SIGNED: Final = 0x01  # MAVLINK_IFLAG_SIGNED
V2_HEADER: Final = 10
V1_HEADER: Final = 6
SIGNATURE: Final = 13
_LINK_TIME: Final = struct.Struct("<BQ")  # link id, then the 48-bit timestamp (7 bytes used)


class FrameSigner:
    """Signs frames with one link's key, link id and timestamp."""

    def __init__(self, key: bytes, link_id: int = 0) -> None:
        if len(key) != KEY_BYTES:
            raise KeyError_(f"signing key must be {KEY_BYTES} bytes, not {len(key)}")
        if not 0 <= link_id <= 255:
            raise KeyError_(f"signing link id must be 0..255, not {link_id}")
        self.key = key
        self.link_id = link_id
        self.timestamp = 0  # the last one used

    def sign(self, frame: bytes, now_unix_s: float | None = None) -> bytes | None:
        """``frame`` signed with this link's key; None for a frame that is not whole."""
        parts = _header_and_payload(frame)
        if parts is None:
            return None
        header, payload, msg_id = parts
        msgtype = mavlink.mavlink_map.get(msg_id)
        if msgtype is None:
            return None
        body = bytearray(header + payload)
        crc = mavlink.x25crc(body[1:])
        crc.accumulate(bytes([msgtype.crc_extra]))
        body += struct.pack("<H", crc.crc)
        self.timestamp = max(self.timestamp + 1, signing_timestamp_now(now_unix_s))
        body += _LINK_TIME.pack(self.link_id, self.timestamp)[:7]
        body += hashlib.sha256(self.key + bytes(body)).digest()[:6]
        return bytes(body)


def _header_and_payload(frame: bytes) -> tuple[bytes, bytes, int] | None:
    """A signed MAVLink 2 header (flags set, the frame's own otherwise), the payload, the id."""
    if len(frame) < V1_HEADER + 2:
        return None
    magic, length = frame[0], frame[1]
    if magic == mavlink.PROTOCOL_MARKER_V2:
        signed = bool(frame[2] & SIGNED)
        if len(frame) != V2_HEADER + length + 2 + (SIGNATURE if signed else 0):
            return None
        header = bytes([magic, length, frame[2] | SIGNED]) + frame[3:V2_HEADER]
        msg_id = int.from_bytes(frame[7:10], "little")
        return header, frame[V2_HEADER : V2_HEADER + length], msg_id
    if magic == mavlink.PROTOCOL_MARKER_V1 and len(frame) == V1_HEADER + length + 2:
        seq, system, component, msg_id = frame[2], frame[3], frame[4], frame[5]
        header = bytes([mavlink.PROTOCOL_MARKER_V2, length, SIGNED, 0, seq, system, component])
        return header + msg_id.to_bytes(3, "little"), frame[V1_HEADER : V1_HEADER + length], msg_id
    return None
