"""The receiver's counts for one link (SPEC-platform-link.md, "Receiving")."""

from __future__ import annotations

from dataclasses import dataclass, field

from protocol.messages import NAMES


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
