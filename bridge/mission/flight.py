"""The legs over the platform, the hold, the return and the landing.

Each leg: transit at transit height to the (predicted) point, align over it (within a
tolerance, at a small relative speed, for a dwell time), descend to hook height, grab or
release, climb back. Grab failures are retried, then the bucket is skipped.
"""

from __future__ import annotations

from bridge.guidance.targeting import Guidance
from bridge.mission import state as st
from bridge.mission.commands import Gripper, Land, MotorInterlock
from bridge.mission.config import MissionConfig
from bridge.mission.events import CommandAck, GripperAction, GripperOutcome
from bridge.mission.heights import Heights
from bridge.mission.phases import LEG_PHASES, Phase


class Flight(Heights):
    """Legs, hold, return, landing; set-points for each."""

    def __init__(self, cfg: MissionConfig, guidance: Guidance) -> None:
        super().__init__(cfg, guidance)
        self._align_since: float | None = None
        self._resume_to = Phase.TRANSIT
        self._attempts: dict[int, int] = {}
        self._land_acked = False

    def descent_allowed(self, now: float) -> bool:
        """Targets fresh and agreeing with the platform's track, platform GPS good enough, not
        turning hard, and the helicopter heard."""
        g = self.guidance
        fresh = g.age_s(now) <= self.cfg.target_stale_s and not g.disagreeing(now)
        gps = st.platform_gps_ok(self.cfg, self.world)
        return fresh and gps and not self.turning() and not self.vehicle_lost

    def turning(self) -> bool:
        """The platform turns faster than a descent allows."""
        limit, fix = self.cfg.max_descent_turn_deg_s, self.guidance.fix
        return limit is not None and fix is not None and abs(fix.motion.turn_rate_deg_s) > limit

    # --- phase entry ----------------------------------------------------------------------

    def on_enter(self, phase: Phase) -> None:
        self._align_since = None
        if phase is Phase.TRANSIT and self.hook_cmd_m <= 0.0:
            self.hook_cmd_m = self.cfg.transit_height_m
        if phase is Phase.GRAB:
            self._send_gripper(grab=True)
        elif phase is Phase.RELEASE:
            self._send_gripper(grab=False)
        elif phase in (Phase.HOLD, Phase.OFFBOARD_PREP):
            self.freeze_anchor()
        elif phase is Phase.RETURNING:
            self.freeze_anchor()
            pos = self.world.position
            self._climb_first = pos is not None and pos.alt_m < self._return_alt() - 1.0
        elif phase is Phase.LANDING:
            self._land_acked = False
        elif phase is Phase.DONE:
            self.report.finished_s = self.now
            if self.ardupilot:
                self.out.append(MotorInterlock(False))

    def _send_gripper(self, grab: bool) -> None:
        leg = self.leg
        if grab and leg is not None:
            self.report.grab_attempts += 1
            self._attempts[leg.bucket] = self._attempts.get(leg.bucket, 0) + 1
        self.out.append(Gripper(grab))

    # --- operator verbs -------------------------------------------------------------------

    def hold(self, why: str) -> None:
        if self.phase is Phase.HOLD:
            self.note("pause ignored", "already holding")
            return
        self._resume_to = self.phase
        self.go(Phase.HOLD, why)

    def resume(self) -> None:
        if self.phase is not Phase.HOLD:
            self.note("resume ignored", f"not holding ({self.phase.value})")
            return
        to = self._resume_to
        if to in (Phase.ALIGN, Phase.DESCEND, Phase.GRAB, Phase.RELEASE):
            to = Phase.TRANSIT
        if to in LEG_PHASES and self.leg is None:
            to = Phase.CLIMB
        self.go(to, "resumed")

    def skip_bucket(self) -> None:
        leg = self.leg
        if leg is None:
            self.note("skip ignored", "no bucket left")
            return
        if leg.action == "release":
            self.note("skip refused", f"carrying bucket {leg.bucket}: place it or abort")
            return
        self.report.skipped.append(leg.bucket)
        self.alarm("bucket skipped", f"bucket {leg.bucket} by the operator")
        self.next_leg(2)
        if self.phase in LEG_PHASES:
            self.go(Phase.CLIMB, "bucket skipped")
        elif self.phase is Phase.HOLD and self._resume_to in LEG_PHASES:
            self._resume_to = Phase.CLIMB

    def failsafe_action(self) -> None:
        action = self.cfg.missing_action
        if action == "return":
            self.start_return("targets missing")
        elif action == "land":
            self.go(Phase.LANDING, "targets missing")
        else:
            self.hold("targets missing: waiting for the operator")

    # --- progress -------------------------------------------------------------------------

    def _advance(self, now: float) -> None:
        self._ramp(now)
        handler = {
            Phase.TRANSIT: self._transit,
            Phase.ALIGN: self._align,
            Phase.DESCEND: self._descend,
            Phase.GRAB: self._action,
            Phase.RELEASE: self._action,
            Phase.CLIMB: self._climb,
            Phase.RETURNING: self._returning,
            Phase.LANDING: self._landing,
        }.get(self.phase)
        if handler is not None:
            handler()
        else:
            self.advance_ground()

    def next_leg(self, legs: int = 1) -> None:
        """Move past ``legs`` legs, climbing over the point just worked."""
        leg = self.leg
        if leg is not None:
            self._climb_point = leg.point
        self.leg_index += legs

    def _alignment(self) -> tuple[float, float] | None:
        pos, leg = self.world.position, self.leg
        if pos is None or leg is None or self.guidance.fix is None:
            return None
        return st.alignment(self.guidance, leg.point, pos, self.world.position_s)

    def _transit(self) -> None:
        a = self._alignment()
        if a is not None and self.descent_allowed(self.now) and a[0] <= self.cfg.transit_capture_m:
            self.go(Phase.ALIGN, f"{a[0]:.2f} m off")

    def _align(self) -> None:
        a = self._alignment()
        ok = (
            a is not None
            and self.descent_allowed(self.now)
            and self.at_height()
            and a[0] <= self.cfg.align_tolerance_m
            and a[1] <= self.cfg.align_speed_tolerance_m_s
        )
        if not ok:
            self._align_since = None
        elif self._align_since is None:
            self._align_since = self.now
        elif self.now - self._align_since >= self.cfg.align_dwell_s:
            assert a is not None
            self.go(Phase.DESCEND, f"aligned {a[0]:.2f} m, {a[1]:.2f} m/s")

    def _lost_alignment(self) -> bool:
        a = self._alignment()
        if a is None or a[0] <= self.cfg.descent_abort_m:
            return False
        self.note("alignment lost", f"{a[0]:.2f} m off: climbing to realign")
        return True

    def _descend(self) -> None:
        leg = self.leg
        if self._lost_alignment():
            self.go(Phase.ALIGN, "alignment lost")
        elif leg is not None and self.at_height():
            self.go(Phase.GRAB if leg.action == "grab" else Phase.RELEASE, "at hook height")

    def _action(self) -> None:
        if self._lost_alignment():
            self._action_failed("alignment lost")
        elif self.since() >= self.cfg.gripper_timeout_s:
            self._action_failed("no gripper report")

    def _climb(self) -> None:
        if not self.at_height():
            return
        if self.leg is None:
            self.start_return("all buckets done")
        else:
            self.go(Phase.TRANSIT, "at transit height")

    def _returning(self) -> None:
        if self.autopilot_return:
            if not self.world.armed:
                self.go(Phase.DONE, "landed by the autopilot's return")
            return
        pos, home = self.world.position, self.home
        if pos is None or home is None:
            return
        high = pos.alt_m >= self._return_alt() - self.cfg.alt_tolerance_m * 3
        if self._climb_first and high:
            self._climb_first = False
        dist = st.horizontal_m(home.lat_deg, home.lon_deg, pos.lat_deg, pos.lon_deg)
        if not self._climb_first and dist <= self.cfg.home_capture_m:
            self.go(Phase.LANDING, f"{dist:.2f} m from take-off point")

    def _landing(self) -> None:
        if not self.world.armed and self.since() > 0.0:
            self.go(Phase.DONE, "landed and disarmed")
        elif self._land_acked:
            return  # accepted: the autopilot is landing; wait for the disarm
        elif not self.retry(Land()):
            self.alarm("landing not acknowledged", "sending LAND again")
            self._tries = 0

    # --- outcomes -------------------------------------------------------------------------

    def on_ack(self, ack: CommandAck, now: float) -> None:
        if ack.command == "land" and ack.accepted and self.phase is Phase.LANDING:
            self._land_acked = True
        if ack.command != "gripper":
            self.ground_ack(ack)
        elif self.phase in (Phase.GRAB, Phase.RELEASE):
            if not ack.accepted:
                self._action_failed(f"gripper refused {ack.detail}".strip())
            elif self.cfg.gripper_ack_confirms:
                action: GripperAction = "grab" if self.phase is Phase.GRAB else "release"
                self.on_gripper(GripperOutcome(action, True, "acknowledged"), now)

    def on_gripper(self, outcome: GripperOutcome, now: float) -> None:
        leg = self.leg
        expected = {Phase.GRAB: "grab", Phase.RELEASE: "release"}.get(self.phase)
        if leg is None or outcome.action != expected:
            self.note("gripper report ignored", f"{outcome.action} in {self.phase.value}")
            return
        if not outcome.success:
            self._action_failed(outcome.detail or "failed")
            return
        self.note(f"{outcome.action} ok", f"bucket {leg.bucket} at point {leg.point}")
        if outcome.action == "release":
            self.report.delivered.append(leg.bucket)
        self.next_leg()
        self.go(Phase.CLIMB, f"{outcome.action} done")

    def _action_failed(self, why: str) -> None:
        leg = self.leg
        if leg is None:
            return
        if self.phase is Phase.RELEASE:
            self._release_failed(why)
            return
        tries = self._attempts.get(leg.bucket, 0)
        if tries < self.cfg.grab_attempts:
            self.alarm("grab failed", f"bucket {leg.bucket} try {tries}: {why}; retrying")
            self.go(Phase.ALIGN, "retry grab")
            return
        self.alarm("bucket skipped", f"bucket {leg.bucket} after {tries} failed grabs: {why}")
        self.report.skipped.append(leg.bucket)
        self.next_leg(2)
        self.go(Phase.CLIMB, "bucket skipped")

    def _release_failed(self, why: str) -> None:
        leg = self.leg
        assert leg is not None
        self.alarm("release failed", f"bucket {leg.bucket} at point {leg.point}: {why}")
        self.report.dropped.append(leg.bucket)
        self.next_leg()
        self.go(Phase.CLIMB, "release failed")
