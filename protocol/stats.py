"""The receiver's counts for one link (SPEC-platform-link.md, "Receiving")."""

from __future__ import annotations

from dataclasses import dataclass, field

from protocol.messages import NAMES


@dataclass(slots=True)
class DecoderStats:
    """What a receiver has seen on one link; every byte is a yielded message's or discarded.

    ``messages`` counts the messages yielded, by type; ``invalid`` the refused ones, by type.
    """

    messages: dict[str, int] = field(default_factory=lambda: dict.fromkeys(NAMES.values(), 0))
    crc_errors: int = 0
    bad_headers: int = 0
    truncated: int = 0
    bytes_discarded: int = 0
    seq_gaps: int = 0
    bytes_in: int = 0
    #: Messages whose CRC was good but whose values were not (protocol.messages), by type: not
    #: yielded, their bytes counted as discarded, their seq still in the sequence-gap count.
    invalid: dict[str, int] = field(default_factory=lambda: dict.fromkeys(NAMES.values(), 0))

    @property
    def total_messages(self) -> int:
        return sum(self.messages.values())

    @property
    def invalid_values(self) -> int:
        """Messages refused for their values, all types."""
        return sum(self.invalid.values())

    def as_dict(self) -> dict[str, object]:
        """The summary the ``decode`` command prints."""
        return {
            "messages": dict(self.messages),
            "crc_errors": self.crc_errors,
            "bad_headers": self.bad_headers,
            "truncated": self.truncated,
            "bytes_discarded": self.bytes_discarded,
            "seq_gaps": self.seq_gaps,
            "invalid_values": self.invalid_values,
            "invalid": dict(self.invalid),
        }
