"""The vehicle link's parser: pymavlink's generated dialect, used sans-IO, counted.

pymavlink's ``MAVLink.parse_char`` with ``robust_parsing`` returns ``MAVLink_bad_data`` for
junk instead of raising. On top of it this parser resynchronises the way the platform decoder
does: after a bad CRC, a bad length or an unknown message id, the search resumes one byte
after the rejected magic (pymavlink alone would skip the whole claimed length and could lose a
good message inside it). Boot text and other non-MAVLink bytes are counted as discarded.

``require_signing(key)`` turns MAVLink 2 signing on (``bridge.signing``): from then on unsigned
and wrongly signed frames are counted and dropped whole, and so are MAVLink 1 frames (they
cannot carry a signature: a downgrade is refused). The parser is a
``bridge.signing_check.VerifyingMAVLink``: a frame's timestamp counts for its stream only once its
signature verified, so a forged frame cannot push the stream's timestamp ahead of the
vehicle's; frames with the wrong key and replayed frames are counted apart.
``signing_counts(to)`` feeds a ``bridge.signing.SigningWatch``: its ``acks`` are the
COMMAND_ACKs addressed to ``to`` (an answer to another ground station is no answer to us).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from bridge.signing import SigningCounts, sign_outgoing
from bridge.signing_check import VerifyingMAVLink
from bridge.station.addressing import addressed

SIGNED_FLAG = 0x01  # MAVLINK_IFLAG_SIGNED


@dataclass(slots=True)
class MavlinkStats:
    messages: int = 0
    crc_errors: int = 0
    bad_headers: int = 0
    unknown: int = 0
    truncated: int = 0
    bytes_discarded: int = 0
    bytes_in: int = 0
    signed: int = 0
    unsigned_rejected: int = 0
    badsig_rejected: int = 0  # signed and refused: wrong key or replayed
    replay_rejected: int = 0  # of those, a good signature on a timestamp already seen
    mavlink1_rejected: int = 0
    acks: int = 0
    #: COMMAND_ACKs by their (target_system, target_component)
    acks_to: Counter[tuple[int, int]] = field(default_factory=Counter)


class MavlinkParser:
    """Feed MAVLink bytes in any chunks; get the messages they complete."""

    def __init__(self) -> None:
        self.mav = VerifyingMAVLink(None)
        self.mav.robust_parsing = True
        self.stats = MavlinkStats()
        self.signing = False

    def require_signing(self, key: bytes, timestamp: int | None = None) -> None:
        """Accept only frames signed with ``key`` (``timestamp``: the oldest new stream's)."""
        sign_outgoing(self.mav, key, timestamp=timestamp)
        self.mav.signing.sign_outgoing = False  # the parser only checks; senders sign
        self.signing = True

    def signing_counts(self, to: tuple[int, int] | None = None) -> SigningCounts:
        """The counts, with the COMMAND_ACKs addressed to ``to`` (all of them for None)."""
        s = self.stats
        acks = (
            s.acks
            if to is None
            else sum(n for (system, comp), n in s.acks_to.items() if addressed(system, comp, to))
        )
        return SigningCounts(s.signed, self.mav.signing.goodsig_count, s.unsigned_rejected,
                             s.badsig_rejected, s.mavlink1_rejected, acks,
                             s.replay_rejected)  # fmt: skip

    def feed(self, data: bytes) -> list[Any]:
        self.stats.bytes_in += len(data)
        out: list[Any] = []
        m = self.mav.parse_char(data)
        while m is not None:
            if isinstance(m, mavlink2.MAVLink_bad_data | mavlink2.MAVLink_unknown):
                self._reject(m)
            else:
                self._accept(m)
                out.append(m)
            m = self.mav.parse_char(b"")
        return out

    def reset(self) -> None:
        """The stream ended (a link dropped): bytes of an unfinished message are discarded."""
        mav = self.mav
        pending = len(mav.buf) - mav.buf_index
        if pending > 0:
            self.stats.truncated += 1
            self.stats.bytes_discarded += pending
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink2.HEADER_LEN_V1 + 2

    def _accept(self, m: Any) -> None:
        stats = self.stats
        stats.messages += 1
        if m.get_header().incompat_flags & SIGNED_FLAG:
            stats.signed += 1
        if m.get_msgId() == mavlink2.MAVLINK_MSG_ID_COMMAND_ACK:
            stats.acks += 1
            stats.acks_to[(m.target_system, m.target_component)] += 1

    def _reject(self, m: Any) -> None:
        data = bytes(m.data)
        stats = self.stats
        if isinstance(m, mavlink2.MAVLink_bad_data) and m.reason == "Bad prefix":
            stats.bytes_discarded += len(data)
            return
        if isinstance(m, mavlink2.MAVLink_bad_data) and m.reason == "Invalid signature":
            self._refuse(data)  # a whole frame with a good CRC: nothing inside to search
            return
        if isinstance(m, mavlink2.MAVLink_unknown):
            stats.unknown += 1
        elif "CRC" in m.reason:
            stats.crc_errors += 1
        else:
            stats.bad_headers += 1
        stats.bytes_discarded += 1  # the false magic; the rest is searched again
        mav = self.mav
        mav.buf = bytearray(data[1:]) + mav.buf[mav.buf_index :]
        mav.buf_index = 0
        mav.expected_length = mavlink2.HEADER_LEN_V1 + 2

    def _refuse(self, frame: bytes) -> None:
        stats = self.stats
        stats.bytes_discarded += len(frame)
        if frame[0] == mavlink2.PROTOCOL_MARKER_V1:
            stats.mavlink1_rejected += 1
        elif frame[2] & SIGNED_FLAG:
            stats.signed += 1
            stats.badsig_rejected += 1
            if self.mav.last_refusal == "replay":
                stats.replay_rejected += 1
        else:
            stats.unsigned_rejected += 1
