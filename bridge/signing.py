"""MAVLink 2 message signing on the helicopter link: keys, set-up, and watching for refusal.

A key file holds 32 raw bytes, 64 hex digits, or a passphrase; a passphrase becomes its
SHA-256, as MAVProxy's ``signing setup PASSPHRASE`` and QGroundControl derive theirs, so one
file serves deckhand, the simulator, pymavlink and MAVProxy alike.

``sign_outgoing(mav, key)`` makes a pymavlink ``MAVLink`` object sign what it packs, with a
link id and a timestamp in 10 us units since 2015-01-01 that starts at the wall clock and
only grows (MAVLink's replay rule); ``bridge.signing_check.VerifyingMAVLink`` checks what
arrives (signature first, then timestamp). ``SigningWatch`` turns what the
parser saw into the one line an operator needs: when the vehicle refuses our signature (a
signing vehicle drops what it cannot verify without a word, so silence to our commands is the
symptom), or when frames that do not verify arrive beside the vehicle's own.
"""

from __future__ import annotations

import hashlib
import string
import time
from dataclasses import dataclass
from typing import Any

#: MAVLink signing timestamps count 10 us units from 2015-01-01 00:00:00 UTC
SIGNING_EPOCH_UNIX_S = 1_420_070_400
KEY_BYTES = 32


class KeyError_(ValueError):
    """A key file that cannot be read or is empty."""


def key_from_bytes(raw: bytes) -> bytes:
    """The 32-byte secret key a key file's content stands for."""
    if len(raw) == KEY_BYTES:
        return raw
    text = raw.strip()
    if not text:
        raise KeyError_("signing key file is empty")
    if len(text) == 2 * KEY_BYTES and all(chr(c) in string.hexdigits for c in text):
        return bytes.fromhex(text.decode("ascii"))
    return hashlib.sha256(text).digest()


def load_key(path: str) -> bytes:
    """Read a key file; ``KeyError_`` with a one-line reason when it cannot be used."""
    try:
        with open(path, "rb") as f:
            return key_from_bytes(f.read())
    except OSError as exc:
        raise KeyError_(f"cannot read signing key {path}: {exc.strerror}") from None


def signing_timestamp_now(now_unix_s: float | None = None) -> int:
    """The signing timestamp of a wall-clock moment (default: now)."""
    t = time.time() if now_unix_s is None else now_unix_s
    return int((t - SIGNING_EPOCH_UNIX_S) * 1e5)


def _refuse_unsigned(_mav: Any, _msg_id: int) -> bool:
    return False


def sign_outgoing(mav: Any, key: bytes, link_id: int = 0, timestamp: int | None = None) -> None:
    """Sign every message ``mav`` packs from now on, and accept only signed ones it parses.

    pymavlink adds one to the timestamp per message; ``advance_timestamp`` keeps it level
    with the wall clock between messages.
    """
    if len(key) != KEY_BYTES:
        raise KeyError_(f"signing key must be {KEY_BYTES} bytes, not {len(key)}")
    if not 0 <= link_id <= 255:
        raise KeyError_(f"signing link id must be 0..255, not {link_id}")
    s = mav.signing
    s.secret_key = key
    s.link_id = link_id
    s.sign_outgoing = True
    s.timestamp = signing_timestamp_now() if timestamp is None else timestamp
    s.allow_unsigned_callback = _refuse_unsigned


def advance_timestamp(mav: Any, now_unix_s: float | None = None) -> int:
    """Raise ``mav``'s signing timestamp to the wall clock (it never goes back)."""
    s = mav.signing
    s.timestamp = max(int(s.timestamp), signing_timestamp_now(now_unix_s))
    return int(s.timestamp)


@dataclass(frozen=True, slots=True)
class SigningCounts:
    """What a vehicle link's parser saw, signature-wise."""

    signed: int = 0  # well-formed frames that carried a signature (ours to check or not)
    accepted: int = 0  # signatures that verified
    unsigned_rejected: int = 0
    badsig_rejected: int = 0  # signed frames refused: wrong key or replayed
    mavlink1_rejected: int = 0
    acks: int = 0  # COMMAND_ACKs received from the vehicle
    replay_rejected: int = 0  # of badsig_rejected: good signature, timestamp already seen

    @property
    def wrong_key_rejected(self) -> int:
        """Of ``badsig_rejected``: the signature did not verify with our key."""
        return self.badsig_rejected - self.replay_rejected


#: The one line for frames refused while the vehicle's own verify: someone else is sending.
REFUSED_LINE = (
    "frames with a bad signature or a replayed timestamp were refused: another sender on "
    "the vehicle link (the vehicle's own frames still verify)"
)


class SigningWatch:
    """Decides, from counts and commands sent, whether the vehicle refuses our signature.

    Pure: ``command_sent(now)`` for every COMMAND_LONG/COMMAND_INT we send,
    ``observe(counts, now)`` with the parser's counts; ``problem()`` is None while all is
    well, else one line for the operator. ``silence_s`` is how long commands may go
    unanswered while the vehicle is heard before that counts as refusal.
    """

    def __init__(self, signing: bool, silence_s: float = 3.0) -> None:
        self.signing = signing
        self.silence_s = silence_s
        self._counts = SigningCounts()
        self._pending_since: float | None = None
        self._problem: str | None = None

    def command_sent(self, now: float) -> None:
        if self._pending_since is None:
            self._pending_since = now

    def observe(self, counts: SigningCounts, now: float) -> str | None:
        """Update from the parser's counts; returns the current problem line, if any."""
        if counts.acks > self._counts.acks:
            self._pending_since = None
        self._counts = counts
        self._problem = self._diagnose(now)
        return self._problem

    def problem(self) -> str | None:
        return self._problem

    def _diagnose(self, now: float) -> str | None:
        c = self._counts
        if not self.signing:
            if c.signed and self._unanswered(now):
                return "the vehicle signs its MAVLink and ignores our unsigned commands: "\
                    "give --signing-key"  # fmt: skip
            return None
        refused = None if c.accepted else self._nothing_verified()
        if refused is not None:
            return refused
        if self._unanswered(now):
            return "the vehicle does not answer our signed commands: it refuses our signature "\
                "(another key, or a timestamp it has seen)"  # fmt: skip
        if c.badsig_rejected:
            return REFUSED_LINE
        return None

    def _nothing_verified(self) -> str | None:
        c = self._counts
        if c.wrong_key_rejected:
            return "the vehicle's signature does not match our key: check --signing-key"
        if c.replay_rejected:
            return "the vehicle's signing timestamps are more than a minute behind ours "\
                "(or replayed): check its clock"  # fmt: skip
        if c.unsigned_rejected:
            return "the vehicle does not sign its MAVLink: set up signing on it (same key)"
        return None

    def _unanswered(self, now: float) -> bool:
        since = self._pending_since
        return since is not None and now - since >= self.silence_s
