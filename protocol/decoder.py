"""The streaming receiver: bytes in, messages out, every rejection counted.

Follows SPEC-platform-link.md, "Receiving": a header is rejected as soon as its msg_id or len
byte is known to be wrong (never waiting on an unchecked length), a whole message is CRC-checked,
and after any rejection the search resumes one byte after the rejected magic. The result does
not depend on how the stream is cut. ``finish()`` ends a finite input: a message still
incomplete is counted as truncated and the bytes after its magic are searched too.
"""

from __future__ import annotations

import binascii
from dataclasses import dataclass, field

from protocol.codec import MAGIC, OVERHEAD, PAYLOAD_DECODERS
from protocol.messages import NAMES, PAYLOAD_LEN, Message

# Whole-message size by msg_id, as a 256-entry table (0 = not a message id).
_SIZE = [0] * 256
for _mid, _plen in PAYLOAD_LEN.items():
    _SIZE[_mid] = _plen + OVERHEAD
_PLEN = [PAYLOAD_LEN.get(i, -1) for i in range(256)]
_COMPACT_AT = 1 << 16


@dataclass(slots=True)
class DecoderStats:
    """What a receiver has seen on one link; every byte is a message's or discarded."""

    messages: dict[str, int] = field(default_factory=lambda: dict.fromkeys(NAMES.values(), 0))
    crc_errors: int = 0
    bad_headers: int = 0
    truncated: int = 0
    bytes_discarded: int = 0
    seq_gaps: int = 0
    bytes_in: int = 0

    @property
    def total_messages(self) -> int:
        return sum(self.messages.values())

    def as_dict(self) -> dict[str, object]:
        """The summary the ``decode`` command prints."""
        return {
            "messages": dict(self.messages),
            "crc_errors": self.crc_errors,
            "bad_headers": self.bad_headers,
            "truncated": self.truncated,
            "bytes_discarded": self.bytes_discarded,
            "seq_gaps": self.seq_gaps,
        }


class Decoder:
    """Feed link bytes in any chunks; get the messages they complete."""

    __slots__ = ("_buf", "_last_seq", "_pos", "stats")

    def __init__(self) -> None:
        self._buf = bytearray()
        self._pos = 0
        self._last_seq: int | None = None
        self.stats = DecoderStats()

    @property
    def pending(self) -> int:
        """Bytes held while waiting for the rest of a message."""
        return len(self._buf) - self._pos

    def feed(self, data: bytes | bytearray | memoryview) -> list[Message]:
        """Take the next bytes of the stream; return the messages they complete, in order."""
        self.stats.bytes_in += len(data)
        self._buf += data
        out: list[Message] = []
        self._scan(out, final=False)
        return out

    def finish(self) -> list[Message]:
        """End of a finite input: count an incomplete message as truncated, search past it."""
        out: list[Message] = []
        self._scan(out, final=True)
        return out

    def _scan(self, out: list[Message], final: bool) -> None:
        buf = self._buf
        n = len(buf)
        pos = self._pos
        stats = self.stats
        find = buf.find
        crc_hqx = binascii.crc_hqx
        size_of = _SIZE
        while True:
            i = find(MAGIC, pos)
            if i < 0:
                # Keep a last 0xEB: it may be the first half of a magic.
                keep = 1 if (not final and n > pos and buf[n - 1] == 0xEB) else 0
                stats.bytes_discarded += n - keep - pos
                pos = n - keep
                break
            if i > pos:
                stats.bytes_discarded += i - pos
                pos = i
            if i + 2 >= n:  # magic only: header not yet seen
                if final:
                    stats.truncated += 1
                    stats.bytes_discarded += 1
                    pos = i + 1
                    continue
                break
            size = size_of[buf[i + 2]]
            if size == 0 or (i + 4 < n and buf[i + 4] != _PLEN[buf[i + 2]]):
                stats.bad_headers += 1
                stats.bytes_discarded += 1
                pos = i + 1
                continue
            end = i + size
            if end > n:
                if final:
                    stats.truncated += 1
                    stats.bytes_discarded += 1
                    pos = i + 1
                    continue
                break
            crc = buf[end - 2] | (buf[end - 1] << 8)
            if crc_hqx(memoryview(buf)[i + 2 : end - 2], 0xFFFF) != crc:
                stats.crc_errors += 1
                stats.bytes_discarded += 1
                pos = i + 1
                continue
            mid = buf[i + 2]
            seq = buf[i + 3]
            msg = PAYLOAD_DECODERS[mid](buf, i + 5, seq)
            out.append(msg)
            stats.messages[msg.name] += 1
            last = self._last_seq
            if last is not None:
                stats.seq_gaps += (seq - last - 1) & 0xFF
            self._last_seq = seq
            pos = end
        if pos >= _COMPACT_AT or pos == n:
            del buf[:pos]
            pos = 0
        self._pos = pos
