"""The cargo mission as a pure state machine: events and ``now`` in, commands out.

``Mission(config).handle(event, now)`` takes one event, ``tick(now)`` advances time (call it at
10 Hz or more), and ``step(now, events)`` does both. Each returns the commands to carry out,
including ``Record`` values for every state change and alarm. Nothing here reads a clock or
touches a link, so a whole mission runs in a test on plain ``now`` floats.
"""

from __future__ import annotations

from collections.abc import Iterable

from bridge.guidance.gates import Geofence
from bridge.guidance.setpoint import SetPoint
from bridge.guidance.targeting import Guidance
from bridge.mission import state as st
from bridge.mission.commands import Command, SendSetPoint
from bridge.mission.config import MissionConfig
from bridge.mission.events import (
    CommandAck,
    Event,
    GripperOutcome,
    OperatorAction,
    StatusIn,
    SurveyIn,
    TargetsIn,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehiclePosition,
    VehicleText,
)
from bridge.mission.flight import Flight
from bridge.mission.phases import (
    FINAL_PHASES,
    GROUND_PHASES,
    LEG_PHASES,
    LOW_PHASES,
    Phase,
)
from bridge.mission.text import gripper_outcome_from_text, runup_complete


class Mission(Flight):
    """The cargo run: preflight, take-off, four buckets, home and land, with failsafes."""

    def __init__(self, config: MissionConfig | None = None) -> None:
        cfg = config or MissionConfig()
        super().__init__(cfg, Guidance(cfg.guidance))
        self._stale_alarmed = False
        self._missing_handled = False
        self._gps_alarmed = False
        self._turn_noted = False
        self._fence_alarmed = False
        self._last_sp_s = -1e9

    # --- the public face ----------------------------------------------------------------

    def step(self, now: float, events: Iterable[Event] = ()) -> list[Command]:
        """Handle every event, then advance to ``now``."""
        out: list[Command] = []
        for event in events:
            out += self.handle(event, now)
        return out + self.tick(now)

    def handle(self, event: Event, now: float) -> list[Command]:
        """Take one event in; returns the commands it causes at once."""
        self.out = []
        self._intake(event, now)
        return self._flush()

    def tick(self, now: float) -> list[Command]:
        """Advance time: failsafes, phase progress, and the set-point stream."""
        self.out = []
        self.now = now
        if self.phase not in FINAL_PHASES and self.phase is not Phase.IDLE:
            self._watch_vehicle(now)
            if not self.vehicle_lost:
                self._watch_platform(now)
                self._advance(now)
                if now - self._last_sp_s >= self.cfg.setpoint_period_s:
                    self._emit_setpoint(now)
        return self._flush()

    # --- events ---------------------------------------------------------------------------

    def _intake(self, event: Event, now: float) -> None:
        self.now = now
        w = self.world
        match event:
            case TargetsIn():
                self._on_targets(event, now)
            case StatusIn():
                w.status = event.status
                self.guidance.set_fix_type(event.status.fix_type)
            case SurveyIn():
                self._on_survey(event)
            case VehicleHeartbeat():
                w.heartbeat_s, w.armed, w.mode = now, event.armed, event.mode
            case VehiclePosition():
                w.position, w.position_s = event, now
            case VehicleGps():
                w.vehicle_fix = event.fix_type
            case VehicleEkf():
                w.ekf_ready = event.ready
            case VehicleText():
                self._on_text(event, now)
            case CommandAck():
                self.on_ack(event, now)
            case GripperOutcome():
                self.on_gripper(event, now)
            case OperatorAction():
                self._on_operator(event, now)

    def _on_targets(self, event: TargetsIn, now: float) -> None:
        verdict = self.guidance.accept(event.targets, event.arrival_s, event.n_bytes)
        if verdict.note:
            self.note(verdict.note_name, verdict.note)
        if verdict.alarm:  # the first rejection of an episode: one alarm, and off the deck
            self.alarm("target jump", verdict.alarm)
            if self.phase in LOW_PHASES:
                self.go(Phase.ALIGN, "targets disagree with the platform's track")
        if not verdict.accepted:
            return
        soon = now - self._last_sp_s < self.cfg.setpoint_min_interval_s
        if self.phase in LEG_PHASES and not self.vehicle_lost and not soon:
            self._emit_setpoint(now)

    def _on_survey(self, event: SurveyIn) -> None:
        try:
            self.guidance.set_offsets(event.survey.offsets)
        except ValueError as exc:
            self.alarm("survey refused", str(exc))
            return
        self.world.survey = event.survey

    def _on_text(self, event: VehicleText, now: float) -> None:
        if self.phase is Phase.RUNUP and runup_complete(event.text):
            self.runup_done = True
        outcome = gripper_outcome_from_text(event.text)
        if outcome is not None:
            self.on_gripper(outcome, now)

    # --- operator -------------------------------------------------------------------------

    def _on_operator(self, event: OperatorAction, now: float) -> None:
        self.record("operator", event.kind, f"in {self.phase.value}")
        kind = event.kind
        if kind == "start":
            if self.phase is Phase.IDLE:
                self.report.started_s = now
                self.go(Phase.PREFLIGHT, "operator start")
            else:
                self.note("start ignored", f"mission already {self.phase.value}")
        elif self.phase in FINAL_PHASES or self.phase is Phase.IDLE:
            self.note(f"{kind} ignored", f"mission {self.phase.value}")
        elif kind == "pause":
            self.hold("operator pause")
        elif kind == "resume":
            self.resume()
        elif kind == "skip":
            self.skip_bucket()
        elif kind == "abort":
            self.abort("operator abort")

    def abort(self, why: str) -> None:
        if self.phase in (Phase.LANDING, Phase.RETURNING):
            self.note("abort ignored", f"already {self.phase.value}")
        elif self.phase in GROUND_PHASES or (self.phase is Phase.HOLD and not self.airborne):
            self.disarm_and_stop(why)
        else:
            self.start_return(why)

    # --- failsafes ------------------------------------------------------------------------

    def _watch_vehicle(self, now: float) -> None:
        ok = st.heartbeat_ok(self.cfg, self.world, now)
        if self.phase is Phase.PREFLIGHT:
            return
        if not ok and not self.vehicle_lost:
            self.vehicle_lost = True
            self.alarm("vehicle heartbeat lost", f"waiting in {self.phase.value}")
        elif ok and self.vehicle_lost:
            self.vehicle_lost = False
            self.note("vehicle heartbeat back", f"resuming {self.phase.value}")
            if self.phase in LOW_PHASES:
                self.go(Phase.ALIGN, "realign after heartbeat loss")

    def _watch_platform(self, now: float) -> None:
        if self.phase not in LEG_PHASES:
            return
        self._watch_gps()
        self._watch_turn()
        age = self.guidance.age_s(now)
        if age > self.cfg.target_missing_s:
            if not self._missing_handled:
                self._missing_handled = True
                self.alarm("targets missing", f"{age:.1f} s: {self.cfg.missing_action}")
                self.failsafe_action()
            return
        if age > self.cfg.target_stale_s:
            if not self._stale_alarmed:
                self._stale_alarmed = True
                self.freeze_anchor()
                self.alarm("targets stale", f"{age:.2f} s old: no descent, climbing to safety")
            if self.phase in LOW_PHASES:
                self.go(Phase.ALIGN, "targets stale")
            return
        if self._stale_alarmed:
            self.note("targets fresh again", f"{age:.2f} s old")
        self._stale_alarmed = self._missing_handled = False

    def _watch_turn(self) -> None:
        turning = self.turning()
        if turning and not self._turn_noted:
            rate = self.guidance.fix.motion.turn_rate_deg_s if self.guidance.fix else 0.0
            self.note("platform turning", f"{rate:+.1f} deg/s: no descent until it straightens")
        self._turn_noted = turning
        if turning and self.phase in LOW_PHASES:
            self.go(Phase.ALIGN, "platform turning")

    def _watch_gps(self) -> None:
        good = st.platform_gps_ok(self.cfg, self.world)
        if not good and not self._gps_alarmed:
            self._gps_alarmed = True
            fix = self.world.status.fix_type if self.world.status else None
            self.alarm("platform GPS degraded", f"fix {fix}: no descent until it recovers")
        elif good and self._gps_alarmed:
            self._gps_alarmed = False
            self.note("platform GPS recovered")
        if not good and self.phase in LOW_PHASES:
            self.go(Phase.ALIGN, "platform GPS degraded")

    # --- set-points -----------------------------------------------------------------------

    def _emit_setpoint(self, now: float) -> None:
        sp = self.desired_setpoint(now)
        if sp is None:
            return
        sp = self._fence(sp)
        self._last_sp_s = now
        self.out.append(SendSetPoint(sp))

    def geofence(self) -> Geofence | None:
        """The fence around the take-off point (None before the take-off point is known)."""
        home = self.home
        if home is None:
            return None
        return Geofence(
            home.lat_deg, home.lon_deg, home.alt_m, self.cfg.fence_radius_m, self.cfg.fence_height_m
        )

    def _fence(self, sp: SetPoint) -> SetPoint:
        fence = self.geofence()
        if fence is None:
            return sp
        sp, alarm = fence.clamp(sp)
        if alarm and not self._fence_alarmed:
            self.alarm("geofence", alarm)
        self._fence_alarmed = bool(alarm)
        return sp

    def _flush(self) -> list[Command]:
        out, self.out = self.out, []
        return out
