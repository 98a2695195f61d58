"""MAVLink 2 signing keys: a key file holds 32 raw bytes, 64 hex digits, or a passphrase.

A passphrase becomes its SHA-256, as MAVProxy's ``signing setup PASSPHRASE`` and QGroundControl
derive theirs, so one file serves the simulator, pymavlink and MAVProxy alike.
"""

from __future__ import annotations

import hashlib
import string
import time

#: MAVLink signing timestamps count 10 us units from 2015-01-01 00:00:00 UTC
SIGNING_EPOCH_UNIX_S = 1_420_070_400


class KeyError_(ValueError):
    """A key file that cannot be read or is empty."""


def key_from_bytes(raw: bytes) -> bytes:
    """The 32-byte secret key a key file's content stands for."""
    if len(raw) == 32:
        return raw
    text = raw.strip()
    if not text:
        raise KeyError_("signing key file is empty")
    if len(text) == 64 and all(chr(c) in string.hexdigits for c in text):
        return bytes.fromhex(text.decode("ascii"))
    return hashlib.sha256(text).digest()


def load_key(path: str) -> bytes:
    try:
        with open(path, "rb") as f:
            return key_from_bytes(f.read())
    except OSError as exc:
        raise KeyError_(f"cannot read signing key {path}: {exc.strerror}") from None


def signing_timestamp_now() -> int:
    """The current wall-clock signing timestamp (for a vehicle that starts signing now)."""
    return int((time.time() - SIGNING_EPOCH_UNIX_S) * 1e5)
