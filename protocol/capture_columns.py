"""CaptureColumns: a decoded capture as column tables, and as a lazy sequence of messages."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Final, overload

from protocol.capture_build import build_messages
from protocol.columns import Rows
from protocol.messages import MSG_ACK, MSG_STATUS, MSG_SURVEY, MSG_TARGETS, Message
from protocol.stats import DecoderStats

#: Messages built at a time while iterating, so iteration holds only a block of objects.
ITER_BLOCK: Final = 8192


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class CaptureColumns(Sequence[Message]):
    """A capture's messages: one structured array per type, and the receiver's counts.

    Each table (protocol.columns for the dtypes) has a row per message of its type, in
    stream order, with ``index`` (its place among all the messages) and ``offset`` (the byte
    offset of its magic). As a sequence, it is the streaming Decoder's messages, in order,
    each built when it is asked for; ``messages()`` builds them all at once. Messages refused
    for their values are in no table (``stats.invalid`` counts them).
    """

    targets: Rows
    statuses: Rows
    surveys: Rows
    acks: Rows
    stats: DecoderStats
    #: One line per message refused for its values (the newest INVALID_KEPT), stream order.
    invalid: tuple[str, ...] = ()

    @classmethod
    def from_tables(
        cls, tables: dict[int, Rows], stats: DecoderStats, invalid: tuple[str, ...] = ()
    ) -> CaptureColumns:
        return cls(
            tables[MSG_TARGETS],
            tables[MSG_STATUS],
            tables[MSG_SURVEY],
            tables[MSG_ACK],
            stats,
            invalid,
        )

    def tables(self) -> dict[int, Rows]:
        """The tables by msg_id."""
        return {
            MSG_TARGETS: self.targets,
            MSG_STATUS: self.statuses,
            MSG_SURVEY: self.surveys,
            MSG_ACK: self.acks,
        }

    def messages(self, start: int = 0, stop: int | None = None) -> list[Message]:
        """The message objects of stream indices [start, stop) (all by default), in order."""
        n = len(self)
        stop = n if stop is None else min(max(stop, 0), n)
        start = min(max(start, 0), stop)
        return build_messages(self.tables(), start, stop)

    def __len__(self) -> int:
        return self.targets.size + self.statuses.size + self.surveys.size + self.acks.size

    def __iter__(self) -> Iterator[Message]:
        n = len(self)
        for start in range(0, n, ITER_BLOCK):
            yield from self.messages(start, start + ITER_BLOCK)

    @overload
    def __getitem__(self, index: int) -> Message: ...

    @overload
    def __getitem__(self, index: slice) -> list[Message]: ...

    def __getitem__(self, index: int | slice) -> Message | list[Message]:
        n = len(self)
        if isinstance(index, slice):
            start, stop, step = index.indices(n)
            if step == 1:
                return self.messages(start, stop)
            return [self.messages(k, k + 1)[0] for k in range(start, stop, step)]
        k = index + n if index < 0 else index
        if not 0 <= k < n:
            raise IndexError(f"message {index} of a capture of {n}")
        return self.messages(k, k + 1)[0]
