"""Per-link statistics, sans-IO: what MAVProxy's ``link`` command shows, and more.

Feed it bytes and messages with their arrival times, and the decoder's error counts; ask for a
``LinkStatsSnapshot`` at any ``now``. Rates are over a sliding window (default 5 s). Loss is
a percentage of the messages the sender sent: lost / (received + lost). For the platform
link "lost" is the Decoder's sequence gaps; for MAVLink it is counted per (system, component)
from the MAVLink sequence byte, as each sender numbers its own messages.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

Source = tuple[int, int]


@dataclass(frozen=True, slots=True)
class SourceLoss:
    """Sequence loss of one MAVLink sender (system, component)."""

    system: int
    component: int
    received: int
    lost: int

    @property
    def loss_pct(self) -> float:
        return loss_pct(self.received, self.lost)


def loss_pct(received: int, lost: int) -> float:
    """lost / (received + lost) as a percentage; 0 when nothing was expected."""
    total = received + lost
    return 100.0 * lost / total if total else 0.0


@dataclass(frozen=True, slots=True)
class LinkStatsSnapshot:
    """One link's figures at loop time ``t``, for the console and the daemon's status line."""

    link: str
    role: str
    t: float
    up: bool
    messages: int
    rates_hz: dict[str, float]
    msg_rate_hz: float
    bytes_in: int
    bytes_per_s: float
    crc_errors: int
    bad_headers: int
    bytes_discarded: int
    lost: int
    loss_pct: float
    last_message_age_s: float | None
    sources: tuple[SourceLoss, ...] = field(default=())
    #: Messages whose CRC was good but whose values were not (non-finite, out of range).
    invalid_values: int = 0
    #: Datagrams from a peer, or messages from a system, other than the pinned one: dropped.
    foreign: int = 0
    #: An endpoint's (``bridge.router``): messages the router sent to it, and their rate.
    sent: int = 0
    sent_rate_hz: float = 0.0
    #: An endpoint's: messages it sent that the router dropped (read-only) or refused (safety).
    refused: int = 0
    #: Frames a signed link's parser dropped: unsigned, MAVLink 1, wrong key or replayed.
    signature_refused: int = 0

    def line(self) -> str:
        """A short one-line summary: ``name: 20.0 msg/s 1140 B/s loss 0.0% crc 0 age 0.05 s``."""
        age = "-" if self.last_message_age_s is None else f"{self.last_message_age_s:.2f} s"
        state = "" if self.up else " DOWN"
        out = (
            f" out {self.sent_rate_hz:.1f} msg/s refused {self.refused}"
            if self.role == "endpoint"
            else ""
        )
        if self.signature_refused:
            out += f" badsig {self.signature_refused}"
        return (
            f"{self.link}{state}: {self.msg_rate_hz:.1f} msg/s {self.bytes_per_s:.0f} B/s "
            f"loss {self.loss_pct:.1f}% crc {self.crc_errors} bad {self.bad_headers} "
            f"invalid {self.invalid_values} foreign {self.foreign} age {age}{out}"
        )


class _SeqTracker:
    __slots__ = ("last", "lost", "received")

    def __init__(self) -> None:
        self.last = -1
        self.received = 0
        self.lost = 0

    def see(self, seq: int) -> None:
        if self.last >= 0:
            self.lost += (seq - self.last - 1) & 0xFF
        self.last = seq
        self.received += 1


class LinkStats:
    """Accumulates one link's statistics; every method takes ``now`` (loop time, seconds)."""

    def __init__(self, link: str, role: str = "", window_s: float = 5.0) -> None:
        if window_s <= 0:
            raise ValueError(f"window_s must be positive, got {window_s}")
        self.link = link
        self.role = role
        self.window_s = window_s
        self.messages = 0
        self.bytes_in = 0
        self.crc_errors = 0
        self.bad_headers = 0
        self.bytes_discarded = 0
        self.seq_lost = 0
        self.invalid_values = 0
        self.foreign = 0
        self.sent = 0
        self.refused = 0
        self.signature_refused = 0
        self._sent_times: deque[float] = deque()
        self._msg_times: deque[tuple[float, str]] = deque()
        self._byte_times: deque[tuple[float, int]] = deque()
        self._sources: dict[Source, _SeqTracker] = {}
        self._first: float | None = None
        self._last_msg: float | None = None

    def on_bytes(self, n: int, now: float) -> None:
        """A chunk of ``n`` bytes arrived."""
        self.bytes_in += n
        self._byte_times.append((now, n))
        if self._first is None:
            self._first = now
        self._prune(now)

    def on_message(
        self, msg_type: str, now: float, source: Source | None = None, seq: int | None = None
    ) -> None:
        """A message arrived; MAVLink messages give their (system, component) and seq."""
        self.messages += 1
        self._msg_times.append((now, msg_type))
        self._last_msg = now
        if self._first is None:
            self._first = now
        if source is not None and seq is not None:
            tracker = self._sources.get(source)
            if tracker is None:
                tracker = self._sources[source] = _SeqTracker()
            tracker.see(seq)
        if len(self._msg_times) > 64:
            self._prune(now)

    def set_errors(
        self,
        *,
        crc_errors: int,
        bad_headers: int,
        bytes_discarded: int,
        seq_lost: int | None = None,
        invalid_values: int | None = None,
    ) -> None:
        """The decoder's running counts (it is the one that sees them)."""
        self.crc_errors = crc_errors
        self.bad_headers = bad_headers
        self.bytes_discarded = bytes_discarded
        if seq_lost is not None:
            self.seq_lost = seq_lost
        if invalid_values is not None:
            self.invalid_values = invalid_values

    def on_foreign(self, n: int = 1) -> None:
        """``n`` datagrams or messages from someone other than the pinned peer or system."""
        self.foreign += n

    def on_sent(self, now: float) -> None:
        """The router sent one message to this endpoint."""
        self.sent += 1
        self._sent_times.append(now)
        if self._first is None:
            self._first = now
        if len(self._sent_times) > 64:
            self._prune(now)

    def on_refused(self) -> None:
        """A message from this endpoint was dropped (read-only) or refused (safety)."""
        self.refused += 1

    def _prune(self, now: float) -> None:
        edge = now - self.window_s
        msgs, chunks, sent = self._msg_times, self._byte_times, self._sent_times
        while sent and sent[0] <= edge:
            sent.popleft()
        while msgs and msgs[0][0] <= edge:
            msgs.popleft()
        while chunks and chunks[0][0] <= edge:
            chunks.popleft()

    def _span(self, now: float) -> float:
        if self._first is None:
            return self.window_s
        return max(min(self.window_s, now - self._first), 1.0)

    def sources(self) -> tuple[SourceLoss, ...]:
        """Loss per MAVLink sender, sorted by (system, component)."""
        return tuple(
            SourceLoss(s, c, t.received, t.lost) for (s, c), t in sorted(self._sources.items())
        )

    def snapshot(self, now: float, up: bool = True) -> LinkStatsSnapshot:
        """The figures as of ``now``."""
        self._prune(now)
        span = self._span(now)
        counts: dict[str, int] = {}
        for _, kind in self._msg_times:
            counts[kind] = counts.get(kind, 0) + 1
        sources = self.sources()
        if sources:
            received = sum(s.received for s in sources)
            lost = sum(s.lost for s in sources)
        else:
            received, lost = self.messages, self.seq_lost
        return LinkStatsSnapshot(
            link=self.link,
            role=self.role,
            t=now,
            up=up,
            messages=self.messages,
            rates_hz={k: n / span for k, n in sorted(counts.items())},
            msg_rate_hz=len(self._msg_times) / span,
            bytes_in=self.bytes_in,
            bytes_per_s=sum(n for _, n in self._byte_times) / span,
            crc_errors=self.crc_errors,
            bad_headers=self.bad_headers,
            bytes_discarded=self.bytes_discarded,
            lost=lost,
            loss_pct=loss_pct(received, lost),
            last_message_age_s=None if self._last_msg is None else now - self._last_msg,
            sources=sources,
            invalid_values=self.invalid_values,
            foreign=self.foreign,
            sent=self.sent,
            sent_rate_hz=len(self._sent_times) / span,
            refused=self.refused,
            signature_refused=self.signature_refused,
        )
