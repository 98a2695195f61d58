"""A MAVLink 2 signature check that verifies before it trusts: ``VerifyingMAVLink``.

pymavlink's own ``MAVLink.check_signature`` stores a frame's timestamp for its stream (link
id, system, component) before it checks the signature, so one forged frame stamped 2^48-1
would make every genuine frame after it a replay and cut the vehicle off for good. This
subclass of the generated dialect's ``MAVLink`` checks the signature first; the bridge's
parser (``bridge.station.mavlink_parser``) and the simulated helicopter use it. It is kept
apart from ``bridge.signing`` so that the command line's option handling does not load pymavlink.
"""

from __future__ import annotations

import hashlib
import hmac
import struct
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

#: A new stream's first timestamp may be at most this far (10 us units) behind ours: 1 minute.
NEW_STREAM_SLACK = 6_000_000
_TIMESTAMP = struct.Struct("<IH")  # the signature block's 48-bit timestamp, low then high


class VerifyingMAVLink(mavlink2.MAVLink):  # type: ignore[misc]
    """The dialect's ``MAVLink``, whose signature check verifies first and only then trusts.

    A signed frame is checked in this order: the signature (SHA-256 over our key and the
    frame), then the timestamp against its stream's (link id, system, component) last one, or
    for a new stream against our own timestamp less one minute (MAVLink's rule). Only a frame
    that passes both moves its stream's timestamp on. ``wrong_key`` and ``replayed`` count the
    frames refused for each reason; ``last_refusal`` names the reason of the latest.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.wrong_key = 0
        self.replayed = 0
        self.last_refusal = ""

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:
        s = self.signing
        assert s.secret_key is not None
        sig = hashlib.sha256(bytes(s.secret_key) + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(sig, bytes(msgbuf[-6:])):
            return self._refused("wrong key")
        low, high = _TIMESTAMP.unpack(bytes(msgbuf[-12:-6]))
        timestamp = low + (high << 32)
        stream = (msgbuf[-13], srcSystem, srcComponent)
        last = s.stream_timestamps.get(stream)
        oldest = s.timestamp - NEW_STREAM_SLACK if last is None else last + 1
        if timestamp < oldest:
            return self._refused("replay")
        s.stream_timestamps[stream] = timestamp
        s.timestamp = max(s.timestamp, timestamp)  # we next sign with at least this
        return True

    def _refused(self, reason: str) -> bool:
        if reason == "replay":
            self.replayed += 1
        else:
            self.wrong_key += 1
        self.last_refusal = reason
        return False
