"""The streaming receiver: bytes in, messages out, every rejection counted.

Follows SPEC-platform-link.md, "Receiving": a header is rejected as soon as its msg_id or len
byte is known to be wrong (never waiting on an unchecked length), a whole message is CRC-checked,
and after any rejection the search resumes one byte after the rejected magic. The result does
not depend on how the stream is cut. ``finish()`` ends a finite input: a message still
incomplete is counted as truncated and the bytes after its magic are searched too.

A message whose CRC is good but whose values are not (protocol.messages: non-finite, out of
range, faster than any platform) is not yielded: it is counted in ``stats.invalid`` and
described in one line, kept (the newest ``INVALID_KEPT``) until ``take_invalid()``. Its bytes
count as discarded and its seq still counts for the sequence gaps (it was received).
"""

from __future__ import annotations

import struct
from collections import deque

from protocol.codec import (
    CENTI_BY_U16,
    DELTA_DEG_BY_U16,
    MAGIC,
    OVERHEAD,
    PAYLOAD_DECODERS,
)
from protocol.crc import CRC16
from protocol.messages import (
    INVALID_KEPT,
    LAT_SAFE_DEG,
    LON_SAFE_DEG,
    MAX_SPEED_SQ,
    NAMES,
    PAYLOAD_LEN,
    Message,
    Targets,
    check,
    targets_setters,
)
from protocol.stats import DecoderStats

__all__ = ["Decoder", "DecoderStats"]

# Whole-message size by msg_id (0: not a message id), and by msg_id | len << 8 (0: a header
# whose len is not the one its msg_id requires), so a full header is checked with one lookup.
_SIZE = bytes(PAYLOAD_LEN[i] + OVERHEAD if i in PAYLOAD_LEN else 0 for i in range(256))
_HEADER_SIZE = bytearray(1 << 16)
for _mid, _plen in PAYLOAD_LEN.items():
    _HEADER_SIZE[_mid | _plen << 8] = _plen + OVERHEAD
_COMPACT_AT = 1 << 16
_new = object.__new__
#: A TARGETS message from its seq on, as the byte loop reads it: seq, (len), the payload with
#: its int16 fields as uint16 (to index the tables), the stored CRC.
_unpack_targets = struct.Struct("<Bxdd17HH").unpack_from
#: By heading as read (uint16): on the spec's scale, -18000..17999?
_ON_SCALE = [u < 18000 or u >= 47536 for u in range(65536)]
#: By velocity component as read (uint16): slow enough that with any other such component
#: the speed is within the limit (|v| <= limit / sqrt(2))? Faster ones are judged in full.
_SLOW = [c * c * 2.0 <= MAX_SPEED_SQ * 0.999 for c in CENTI_BY_U16]
#: From this many pending bytes on, a feed is decoded column-wise with numpy (the same rules,
#: the same results; fewer bytes do not pay for numpy's per-call cost).
BULK_AT = 32768


class Decoder:
    """Feed link bytes in any chunks; get the messages they complete."""

    __slots__ = ("_buf", "_bulk_at", "_invalid", "_last_seq", "_pos", "stats")

    def __init__(self, bulk_at: int = BULK_AT) -> None:
        """``bulk_at``: feeds leaving this many bytes pending or more take the numpy pass."""
        self._bulk_at = bulk_at
        self._buf = bytearray()
        self._pos = 0
        self._last_seq: int | None = None
        self._invalid: deque[str] = deque(maxlen=INVALID_KEPT)
        self.stats = DecoderStats()

    @property
    def pending(self) -> int:
        """Bytes held while waiting for the rest of a message."""
        return len(self._buf) - self._pos

    def take_invalid(self) -> list[str]:
        """The descriptions of the messages refused for their values since the last call.

        Only the newest ``INVALID_KEPT`` are kept; ``stats.invalid`` counts them all.
        """
        out = list(self._invalid)
        self._invalid.clear()
        return out

    def feed(self, data: bytes | bytearray | memoryview) -> list[Message]:
        """Take the next bytes of the stream; return the messages they complete, in order."""
        self.stats.bytes_in += len(data)
        self._buf += data
        out: list[Message] = []
        if len(self._buf) - self._pos >= self._bulk_at:
            self._scan_bulk(out)
        else:
            self._scan(out, final=False)
        return out

    def finish(self) -> list[Message]:
        """End of a finite input: count an incomplete message as truncated, search past it."""
        out: list[Message] = []
        self._scan(out, final=True)
        return out

    def _scan_bulk(self, out: list[Message]) -> None:
        # Many bytes at once: the whole-capture decoder's column-wise pass over them, which
        # stops where this loop would wait (protocol.capture.scan, final=False).
        from protocol.capture import add_scan, scan_buffer  # numpy loads on first use only

        result = scan_buffer(self._buf, self._pos, final=False)
        out += result.messages
        self._invalid += result.invalid
        self._last_seq = add_scan(self.stats, result, self._last_seq)
        self._compact(self._pos + result.consumed)

    def _compact(self, pos: int) -> None:
        if pos >= _COMPACT_AT or pos == len(self._buf):
            del self._buf[:pos]
            pos = 0
        self._pos = pos

    def _scan(self, out: list[Message], final: bool) -> None:
        # One pass over the buffer with everything in locals: this loop is the receiver's whole
        # cost per message, so counts are kept in locals and folded into stats once at the end.
        buf = self._buf
        n = len(buf)
        pos = self._pos
        find = buf.find
        crc = CRC16
        size_of = _SIZE
        header_size = _HEADER_SIZE
        append = out.append
        unpack_targets = _unpack_targets
        deg, centi, slow, on_scale = DELTA_DEG_BY_U16, CENTI_BY_U16, _SLOW, _ON_SCALE
        lat_hi, lon_hi = LAT_SAFE_DEG, LON_SAFE_DEG
        lat_lo, lon_lo = -lat_hi, -lon_hi
        judged = self._judged
        new = _new
        set_points, set_vn, set_ve, set_hd, set_seq = targets_setters()
        counts = [0] * 256
        last = self._last_seq
        gaps = discarded = bad = crc_errors = truncated = n_targets = 0
        with memoryview(buf) as view:
            while True:
                if pos + 1 < n and buf[pos] == 0xEB and buf[pos + 1] == 0x90:
                    i = pos
                else:
                    i = find(MAGIC, pos)
                    if i < 0:
                        # Keep a last 0xEB: it may be the first half of a magic.
                        keep = 1 if (not final and n > pos and buf[n - 1] == 0xEB) else 0
                        discarded += n - keep - pos
                        pos = n - keep
                        break
                    discarded += i - pos
                    pos = i
                if i + 4 < n:  # the whole header is here
                    mid = buf[i + 2]
                    end = i + header_size[mid | buf[i + 4] << 8]
                    if end == i:
                        bad += 1
                    elif end > n:
                        if not final:
                            break
                        truncated += 1
                    elif mid == 1:  # TARGETS, 20 Hz: codec's _targets, inlined (5% faster)
                        (
                            seq,
                            a,
                            o,
                            d2,
                            e2,
                            d3,
                            e3,
                            d4,
                            e4,
                            d5,
                            e5,
                            d6,
                            e6,
                            d7,
                            e7,
                            d8,
                            e8,
                            vn,
                            ve,
                            hd,
                            stored_crc,
                        ) = unpack_targets(buf, i + 3)
                        if crc(view[i + 2 : end - 2]) == stored_crc:
                            if last is not None:
                                gaps += (seq - last - 1) & 0xFF
                            last = seq
                            pos = end
                            # Surely valid (protocol.messages): point 1 clear of the poles and
                            # the antimeridian, both velocity components slow, the heading on
                            # the scale. Anything else is judged in full.
                            if (
                                lat_lo <= a <= lat_hi
                                and lon_lo <= o <= lon_hi
                                and slow[vn]
                                and slow[ve]
                                and on_scale[hd]
                            ):
                                m = new(Targets)
                                set_points(
                                    m,
                                    (
                                        (a, o),
                                        (a + deg[d2], o + deg[e2]),
                                        (a + deg[d3], o + deg[e3]),
                                        (a + deg[d4], o + deg[e4]),
                                        (a + deg[d5], o + deg[e5]),
                                        (a + deg[d6], o + deg[e6]),
                                        (a + deg[d7], o + deg[e7]),
                                        (a + deg[d8], o + deg[e8]),
                                    ),
                                )
                                set_vn(m, centi[vn])
                                set_ve(m, centi[ve])
                                set_hd(m, centi[hd])
                                set_seq(m, seq)
                                append(m)
                                n_targets += 1
                            else:
                                discarded += judged(buf, i, seq, out)
                            continue
                        crc_errors += 1
                    elif crc(view[i + 2 : end - 2]) != buf[end - 2] | buf[end - 1] << 8:
                        crc_errors += 1
                    else:
                        seq = buf[i + 3]
                        if last is not None:
                            gaps += (seq - last - 1) & 0xFF
                        last = seq
                        pos = end
                        discarded += judged(buf, i, seq, out)
                        continue
                elif i + 2 < n and size_of[buf[i + 2]] == 0:
                    bad += 1  # msg_id known and wrong: no need to wait for len
                elif not final:
                    break  # wait for the rest of the header
                else:
                    truncated += 1
                # Rejected (or truncated at the end): search on from the byte after the magic.
                discarded += 1
                pos = i + 1
        self._last_seq = last
        counts[1] += n_targets
        stats = self.stats
        for mid, name in NAMES.items():
            stats.messages[name] += counts[mid]
        stats.seq_gaps += gaps
        stats.bytes_discarded += discarded
        stats.bad_headers += bad
        stats.crc_errors += crc_errors
        stats.truncated += truncated
        self._compact(pos)

    def _judged(self, buf: bytearray, i: int, seq: int, out: list[Message]) -> int:
        """Decode and judge the CRC-checked message at ``i``; 0, or its size if refused."""
        mid = buf[i + 2]
        msg = PAYLOAD_DECODERS[mid](buf, i + 5, seq)
        wrong = check(msg)
        if wrong is None:
            out.append(msg)
            self.stats.messages[msg.name] += 1
            return 0
        self.stats.invalid[msg.name] += 1
        self._invalid.append(wrong.describe(msg))
        return _SIZE[mid]
