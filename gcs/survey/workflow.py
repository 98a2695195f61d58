"""The survey, step by step, as the operator does it (no Textual: the console's survey screen
drives it, and tests drive it directly).

Steps: check the platform is still; mark the reference (the antenna on its mount, with the
heading psi0), averaging fixes for a chosen time; then each of the eight points the same way;
review the computed body offsets; save; upload with the SURVEY message, re-sent until ACKed
(an ``Upload``); and confirm that STATUS reports the new survey id. Fixes come from STATUS (the
antenna's own fix), the heading from TARGETS. ``now`` is always an argument. A ``refusal``
callable (the survey service's: the helicopter airborne, a bucket on the hook) stops every step
the operator takes while it gives a reason. On a station the survey service
(``gcs.survey.service``) feeds it and sends what it is due (``due``, ``sent``) with the link's
one sequence counter; ``outgoing`` encodes the frames itself, for a bench without a station.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from gcs.survey.upload import Upload
from protocol import Ack, Status, Survey, Targets, encode
from protocol.messages import ACK_ACCEPTED
from protocol.survey import Mark, body_offsets, mark_from_fixes, offsets_problems

RTK_FIXED = 6
SPREAD_WARN_M = 0.03
STILL_SPEED_M_S = 0.05
STEPS = ("still", "reference", *(f"point {i}" for i in range(1, 9)), "review", "upload", "done")


@dataclass(slots=True)
class MarkInProgress:
    target: int  # 0 reference, 1..8 points
    start: float
    duration_s: float
    fixes: list[tuple[float, float]] = field(default_factory=list)
    alts: list[float] = field(default_factory=list)
    headings: list[float] = field(default_factory=list)
    fix_types: set[int] = field(default_factory=set)


def circular_mean_deg(angles: list[float]) -> float:
    """The mean direction of headings in degrees, in [-180, 180)."""
    s = math.fsum(math.sin(math.radians(a)) for a in angles)
    c = math.fsum(math.cos(math.radians(a)) for a in angles)
    return (math.degrees(math.atan2(s, c)) + 180.0) % 360.0 - 180.0


class SurveyWorkflow:
    """State of one survey; feed it platform messages, ask it what to send."""

    def __init__(
        self,
        survey_id: int,
        duration_s: float = 10.0,
        resend_s: float = 1.0,
        settle_s: float = 1.0,
        place_antenna: Callable[[int | None], None] | None = None,
        refusal: Callable[[], str | None] | None = None,
    ) -> None:
        self.survey_id = survey_id
        #: Why the survey may not go on now ("survey refused: ..."), checked at every step the
        #: operator takes; None when it may.
        self.refusal: Callable[[], str | None] = refusal or (lambda: None)
        self.duration_s = duration_s
        self.resend_s = resend_s
        self.settle_s = settle_s
        self.place_antenna = place_antenna
        self.step = "still"
        self.marks: dict[int, Mark] = {}
        self.heading0_deg: float | None = None
        self.warnings: dict[int, list[str]] = {}
        self.message = "Check that the platform is standing still."
        self.current: MarkInProgress | None = None
        self.speed_m_s: float | None = None
        self.heading_deg: float | None = None
        self.last_status: Status | None = None
        self.offsets: tuple[tuple[float, float], ...] | None = None
        self.upload: Upload | None = None
        self._seq = 0
        self._antenna_on: int | None = None

    # --- what the platform says -------------------------------------------------------------

    def on_targets(self, msg: Targets, now: float) -> None:
        self.speed_m_s = math.hypot(msg.v_north_m_s, msg.v_east_m_s)
        self.heading_deg = msg.heading_deg
        if self.current is not None and self.current.target == 0:
            self.current.headings.append(msg.heading_deg)

    def on_status(self, msg: Status, now: float) -> None:
        self.last_status = msg
        cur = self.current
        if cur is not None and now >= cur.start and not self._moving():
            cur.fixes.append((msg.antenna_lat_deg, msg.antenna_lon_deg))
            cur.alts.append(msg.antenna_alt_m)
            cur.fix_types.add(msg.fix_type)
            if now - cur.start >= cur.duration_s:
                self._finish_mark(cur)
        up = self.upload
        if up is not None and self.step == "upload":
            up.on_status(msg)
        accepted = self.step == "upload" and up is not None and up.accepted
        if accepted and msg.survey_id == self.survey_id & 0xFF:
            self.step = "done"
            self.message = f"STATUS reports survey {msg.survey_id}: the platform uses it."

    def on_ack(self, msg: Ack, now: float) -> None:
        if self.step != "upload" or self.upload is None or not self.upload.on_ack(msg, now):
            return
        if msg.result == ACK_ACCEPTED:
            self.message = "ACK: accepted. Waiting for STATUS to report the new survey id."
        else:
            self.message = f"ACK: the platform rejected the survey (result {msg.result})."

    # --- what the operator does -------------------------------------------------------------

    @property
    def target(self) -> int | None:
        """0 for the reference, 1..8 for a point, None outside the marking steps."""
        if self.step == "reference":
            return 0
        if self.step.startswith("point "):
            return int(self.step.split()[1])
        return None

    def _moving(self) -> bool:
        return self.speed_m_s is not None and self.speed_m_s >= STILL_SPEED_M_S

    def platform_still(self) -> bool:
        return self.speed_m_s is not None and self.speed_m_s < STILL_SPEED_M_S

    def confirm_still(self) -> bool:
        """Leave the first step once the platform is seen standing still."""
        if self.step != "still" or self._refused():
            return False
        if not self.platform_still():
            self.message = "The platform is moving (or silent): stop it before surveying."
            return False
        self._goto("reference")
        return True

    def start_mark(self, now: float) -> bool:
        """Begin averaging fixes for the current step's mark."""
        target = self.target
        if target is None or self.current is not None or self._refused():
            return False
        # Fixes still in flight from before the antenna was set down are not averaged.
        self.current = MarkInProgress(target, now + self.settle_s, self.duration_s)
        name = "the reference" if target == 0 else f"point {target}"
        self.message = f"Averaging fixes at {name} for {self.duration_s:g} s..."
        return True

    def progress(self, now: float) -> float:
        cur = self.current
        if cur is None:
            return 0.0
        return min(1.0, max(0.0, (now - cur.start) / cur.duration_s))

    @property
    def complete(self) -> bool:
        return self.offsets is not None

    def redo(self, target: int) -> None:
        """Mark a step again (from the review)."""
        self.marks.pop(target, None)
        self.offsets = None
        self._goto("reference" if target == 0 else f"point {target}")

    def compute(self) -> tuple[tuple[float, float], ...]:
        """The eight body offsets from the marks (needs all nine)."""
        ref = self.marks[0]
        assert self.heading0_deg is not None
        return body_offsets(ref, self.heading0_deg, [self.marks[i] for i in range(1, 9)])

    def start_upload(self, now: float) -> list[str]:
        """Check the offsets and begin sending SURVEY; returns problems (empty when sent)."""
        if self.offsets is None:
            return ["no offsets computed yet"]
        refused = self.refusal()
        if refused is not None:
            return [refused]
        problems = offsets_problems(self.offsets)
        if problems:
            return problems
        self.step = "upload"
        if self.upload is not None:
            self.upload.cancelled = True
        self.upload = Upload(Survey(self.survey_id, self.offsets), self.resend_s)
        return []

    # --- the upload -------------------------------------------------------------------------

    @property
    def upload_seq(self) -> int | None:
        return None if self.upload is None else self.upload.last_seq

    @property
    def upload_tries(self) -> int:
        return 0 if self.upload is None else self.upload.tries

    @property
    def ack_result(self) -> int | None:
        return None if self.upload is None else self.upload.ack_result

    def due(self, now: float) -> Survey | None:
        """The SURVEY to send now (re-sent every ``resend_s`` until answered), or None."""
        if self.step != "upload" or self.upload is None:
            return None
        return self.upload.due(now)

    def sent(self, seq: int, now: float) -> None:
        """The SURVEY that ``due`` gave went out with ``seq``."""
        assert self.upload is not None
        self.upload.sent(seq, now)
        self.message = f"Uploading survey {self.survey_id} (try {self.upload_tries})..."

    def outgoing(self, now: float) -> list[bytes]:
        """The frames due now, encoded with the workflow's own seq (a bench, no station)."""
        msg = self.due(now)
        if msg is None:
            return []
        seq = self._own_seq()
        self.sent(seq, now)
        return [encode(msg, seq)]

    def _own_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFF
        return self._seq

    # --- internals --------------------------------------------------------------------------

    def _refused(self) -> bool:
        refused = self.refusal()
        if refused is not None:
            self.message = refused[:1].upper() + refused[1:] + "."
        return refused is not None

    def _finish_mark(self, cur: MarkInProgress) -> None:
        self.current = None
        mark = mark_from_fixes(cur.fixes, cur.alts)
        warn = []
        if cur.fix_types != {RTK_FIXED}:
            warn.append("fix was not RTK fixed throughout")
        if mark.spread_m > SPREAD_WARN_M:
            warn.append(f"spread {mark.spread_m * 100:.1f} cm is over {SPREAD_WARN_M * 100:.0f} cm")
        self.marks[cur.target] = mark
        self.warnings[cur.target] = warn
        if cur.target == 0:
            self.heading0_deg = circular_mean_deg(cur.headings) if cur.headings else None
        nxt = next((i for i in range(9) if i not in self.marks), None)
        if nxt is None:
            self.offsets = self.compute()
            self._goto("review")
        else:
            self._goto("reference" if nxt == 0 else f"point {nxt}")

    def _goto(self, step: str) -> None:
        self.step = step
        target = self.target
        # The antenna moves to each point in turn and back on its mount after the last one
        # (or to re-mark the reference); at the start it is on its mount already.
        wanted = target if target else None
        if self.place_antenna is not None and wanted != self._antenna_on:
            self.place_antenna(wanted)
            self._antenna_on = wanted
        if target == 0:
            self.message = "Antenna on its mount: press Enter to mark the reference."
        elif target is not None:
            self.message = f"Set the antenna on point {target}, then press Enter to mark it."
        elif step == "review":
            self.message = "Review the offsets; u uploads them to the platform."
