"""MAVLink 2 signing keys for the simulated helicopter: the same files as deckhand's own.

The key format and its loading live in ``bridge.signing`` (32 raw bytes, 64 hex digits, or a
passphrase hashed with SHA-256 as MAVProxy does); this module re-exports them for the sim.
"""

from __future__ import annotations

from bridge.signing import (
    SIGNING_EPOCH_UNIX_S,
    KeyError_,
    key_from_bytes,
    load_key,
    signing_timestamp_now,
)

__all__ = [
    "SIGNING_EPOCH_UNIX_S",
    "KeyError_",
    "key_from_bytes",
    "load_key",
    "signing_timestamp_now",
]
