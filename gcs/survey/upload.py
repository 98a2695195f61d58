"""One SURVEY upload: re-sent every ``resend_s`` until the platform answers it.

The platform answers with an ACK naming the SURVEY's seq (any of the tries': a late ACK to an
earlier try counts), or shows the survey loaded in its STATUS (bit1, with the id's low 8 bits):
either ends the retries. The upload never sends by itself; whoever owns the link (the survey
service, on the station's one sequence counter per link) asks ``due(now)`` and reports the seq it
sent with (``sent``). ``now`` is always an argument.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from protocol import MSG_SURVEY, Ack, Status, Survey
from protocol.messages import ACK_ACCEPTED

#: The seqs of the last tries an ACK may name (seqs wrap at 256).
KEPT_SEQS = 16


@dataclass(slots=True)
class Upload:
    """The state of one survey's upload (``result`` once answered)."""

    survey: Survey
    resend_s: float = 1.0
    #: The saved version this upload is of, if it is one (its row records the outcome).
    version: int | None = None
    tries: int = 0
    seqs: list[int] = field(default_factory=list)
    ack_result: int | None = None
    ack_at_s: float | None = None
    loaded: bool = False  # STATUS showed this survey loaded
    cancelled: bool = False
    _next_s: float = float("-inf")

    @property
    def answered(self) -> bool:
        return self.ack_result is not None or self.loaded

    @property
    def accepted(self) -> bool:
        return self.ack_result == ACK_ACCEPTED or (self.ack_result is None and self.loaded)

    @property
    def finished(self) -> bool:
        return self.answered or self.cancelled

    @property
    def last_seq(self) -> int | None:
        return self.seqs[-1] if self.seqs else None

    def due(self, now: float) -> Survey | None:
        """The SURVEY to send now, or None (answered, or not yet time to try again)."""
        if self.finished or now < self._next_s:
            return None
        return self.survey

    def sent(self, seq: int, now: float) -> None:
        """The SURVEY went out with ``seq`` at ``now``."""
        self.tries += 1
        self.seqs = [*self.seqs[-(KEPT_SEQS - 1) :], seq]
        self._next_s = now + self.resend_s

    def on_ack(self, msg: Ack, now: float) -> bool:
        """Take an ACK if it answers one of this upload's tries; True if it did."""
        if self.ack_result is not None or msg.acked_msg_id != MSG_SURVEY:
            return False
        if msg.acked_seq not in self.seqs:
            return False
        self.ack_result, self.ack_at_s = msg.result, now
        return True

    def on_status(self, msg: Status) -> bool:
        """Note a STATUS that shows this survey loaded; True the first time it does."""
        if self.loaded or not msg.survey_loaded:
            return False
        self.loaded = msg.survey_id == self.survey.survey_id & 0xFF
        return self.loaded
