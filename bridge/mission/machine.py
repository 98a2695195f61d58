"""The cargo mission as a pure state machine: events and ``now`` in, commands out.

``Mission(config).handle(event, now)`` takes one event, ``tick(now)`` advances time (call it at
10 Hz or more), and ``step(now, events)`` does both. Each returns the commands to carry out,
including ``Record`` values for every state change and alarm. Nothing here reads a clock or
touches a link, so a whole mission runs in a test on plain ``now`` floats.

``Mission`` holds no behaviour of its own beyond routing: the data is one ``MissionContext``,
the phases follow ``bridge.mission.table``, each phase's guard and entry action are in
``bridge.mission.phases.<phase>``, the failsafes in ``bridge.mission.failsafes``, the
operator's actions in ``bridge.mission.operator``.
"""

from __future__ import annotations

from collections.abc import Iterable

from bridge.guidance.gates import Geofence
from bridge.guidance.setpoint import SetPoint
from bridge.guidance.targeting import Guidance
from bridge.mission import checks, failsafes, gripper_reports, heights, refusals, waiting
from bridge.mission.alarms import AlarmSet
from bridge.mission.commands import Command, SendSetPoint
from bridge.mission.config import MissionConfig
from bridge.mission.context import MissionContext
from bridge.mission.events import (
    CommandAck,
    Event,
    GpsTime,
    GripperOutcome,
    OperatorAction,
    StatusIn,
    SurveyIn,
    TargetsIn,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehicleParam,
    VehiclePosition,
    VehiclePrearm,
    VehicleText,
)
from bridge.mission.operator import on_operator
from bridge.mission.phases import (
    FINAL_PHASES,
    LEG_PHASES,
    Leg,
    MissionReport,
    Phase,
    preflight,
    runup,
)
from bridge.mission.state import World
from bridge.mission.table import TICK, build_table, fire, fire_verdict
from bridge.mission.text import gripper_outcome_from_text
from bridge.mission.triggers import Trigger

#: Acknowledgements that are triggers (the others confirm what the world shows anyway).
_ACK_TRIGGERS: dict[str, tuple[Trigger, str]] = {
    "interlock": (Trigger.INTERLOCK_RAISED, "interlock raised"),
    "takeoff": (Trigger.TAKEOFF_ACCEPTED, "take-off accepted"),
    "land": (Trigger.LAND_ACCEPTED, ""),
}


class Mission:
    """The cargo run: preflight, take-off, four buckets, home and land, with failsafes."""

    def __init__(self, config: MissionConfig | None = None) -> None:
        cfg = config or MissionConfig()
        self.ctx = MissionContext(cfg, Guidance(cfg.guidance), build_table(cfg))

    # --- the public face ----------------------------------------------------------------

    def step(self, now: float, events: Iterable[Event] = ()) -> list[Command]:
        """Handle every event, then advance to ``now``."""
        out: list[Command] = []
        for event in events:
            out += self.handle(event, now)
        return out + self.tick(now)

    def handle(self, event: Event, now: float) -> list[Command]:
        """Take one event in; returns the commands it causes at once."""
        self.ctx.out = []
        self._intake(event, now)
        return self._flush()

    def tick(self, now: float) -> list[Command]:
        """Advance time: failsafes, phase progress, and the set-point stream."""
        ctx = self.ctx
        ctx.out = []
        ctx.now = now
        refusals.settle(ctx)
        if ctx.phase is Phase.IDLE:
            preflight.ask_streams(ctx, heard_only=True)  # telemetry before any start
            return self._flush()
        failsafes.clear_ended(ctx, now)  # alarms whose condition ended, in any phase
        if ctx.phase not in FINAL_PHASES:
            failsafes.watch_vehicle(ctx, now)
            told = ctx.guidance.latency_note(now, ctx.report.started_s)
            if told:
                ctx.note(*told)
            if not ctx.vehicle_lost:
                failsafes.watch_platform(ctx, now)
                heights.ramp(ctx, now)
                guard = TICK.get(ctx.phase)
                if guard is not None:
                    fire_verdict(ctx, guard(ctx))
                waiting.watch_stall(ctx)
                if now - ctx.last_sp_s >= ctx.cfg.setpoint_period_s:
                    self._emit_setpoint(now)
        return self._flush()

    # --- what other parts read (the context's fields, and a few of its questions) --------

    @property
    def cfg(self) -> MissionConfig:
        return self.ctx.cfg

    @property
    def guidance(self) -> Guidance:
        return self.ctx.guidance

    @property
    def world(self) -> World:
        return self.ctx.world

    @property
    def phase(self) -> Phase:
        return self.ctx.phase

    @property
    def report(self) -> MissionReport:
        return self.ctx.report

    @property
    def home(self) -> VehiclePosition | None:
        return self.ctx.home

    @property
    def legs(self) -> tuple[Leg, ...]:
        return self.ctx.legs

    @property
    def leg_index(self) -> int:
        return self.ctx.leg_index

    @property
    def leg(self) -> Leg | None:
        """The leg being flown (None when all are done)."""
        return self.ctx.leg

    @property
    def airborne(self) -> bool:
        return self.ctx.airborne

    @property
    def vehicle_lost(self) -> bool:
        return self.ctx.vehicle_lost

    @property
    def hook_cmd_m(self) -> float:
        """The hook's commanded height above the deck (the ramp)."""
        return self.ctx.hook_cmd_m

    def track_point(self) -> int | None:
        return heights.track_point(self.ctx)

    def alt_for(self, hook_height_m: float) -> float:
        return heights.alt_for(self.ctx, hook_height_m)

    def at_height(self) -> bool:
        return heights.at_height(self.ctx)

    @property
    def waiting_for(self) -> str:
        """What the current phase waits for, in one line (``bridge.mission.waiting``)."""
        return waiting.waiting_for(self.ctx)

    @property
    def alarms(self) -> AlarmSet:
        """The mission's alarms: the active ones and the episodes so far."""
        return self.ctx.alarms

    def descent_allowed(self, now: float) -> bool:
        return checks.descent_allowed(self.ctx, now)

    def geofence(self) -> Geofence | None:
        """The fence around the take-off point (None before the take-off point is known)."""
        home, cfg = self.ctx.home, self.ctx.cfg
        if home is None:
            return None
        return Geofence(
            home.lat_deg, home.lon_deg, home.alt_m, cfg.fence_radius_m, cfg.fence_height_m
        )

    # --- events ---------------------------------------------------------------------------

    def _intake(self, event: Event, now: float) -> None:
        ctx = self.ctx
        ctx.now = now
        w = ctx.world
        match event:
            case TargetsIn():
                self._on_targets(event, now)
            case StatusIn():
                w.status = event.status
                ctx.guidance.set_fix_type(event.status.fix_type)
                arrival = now if event.arrival_s is None else event.arrival_s
                ctx.guidance.on_status(event.status, arrival)
            case GpsTime():
                ctx.guidance.gps_clock(event.gps_s, event.station_s)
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
            case VehiclePrearm():
                refusals.prearm_heard(ctx, event.ok)
            case VehicleParam():
                w.params[event.name] = event.value
            case VehicleText():
                refusals.heard_text(ctx, event.severity, event.text)
                preflight.on_text(ctx, event.text)
                runup.on_text(ctx, event.text)
                outcome = gripper_outcome_from_text(event.text)
                if outcome is not None:
                    fire_verdict(ctx, gripper_reports.on_report(ctx, outcome))
            case CommandAck():
                self._on_ack(event)
            case GripperOutcome():
                fire_verdict(ctx, gripper_reports.on_report(ctx, event))
            case OperatorAction():
                on_operator(ctx, event)

    def _on_ack(self, ack: CommandAck) -> None:
        ctx = self.ctx
        if ack.command == "gripper":
            fire_verdict(ctx, gripper_reports.on_ack(ctx, ack))
        elif not ack.accepted:
            refusals.refused(ctx, ack.command, ack.detail)
        elif ack.command == "interlock" and ctx.interlock_sent is False:
            self._interlock_lowered()
        elif ack.command in _ACK_TRIGGERS:
            ctx.world.interlock_low = ctx.world.interlock_low and ack.command != "interlock"
            fire(ctx, *_ACK_TRIGGERS[ack.command])

    def _interlock_lowered(self) -> None:
        """The lowering of the motor interlock is acknowledged: the pre-arm checks run now."""
        if not self.ctx.world.interlock_low:
            self.ctx.note("motor interlock low", "acknowledged")
        self.ctx.world.interlock_low = True

    def _on_targets(self, event: TargetsIn, now: float) -> None:
        ctx = self.ctx
        verdict = ctx.guidance.accept(event.targets, event.arrival_s, event.n_bytes)
        if verdict.note:
            ctx.note(verdict.note_name, verdict.note)
            if verdict.note_name == "targets agree again":  # the last episode ended
                failsafes.clear_target_jump(ctx, verdict.note)
        if verdict.alarm:
            failsafes.target_jump(ctx, verdict.alarm)
        if verdict.note_name == "targets re-anchored":  # ends the episode it may open
            failsafes.clear_target_jump(ctx, verdict.note)
        if not verdict.accepted:
            return
        soon = now - ctx.last_sp_s < ctx.cfg.setpoint_min_interval_s
        if ctx.phase in LEG_PHASES and not ctx.vehicle_lost and not soon:
            self._emit_setpoint(now)

    def _on_survey(self, event: SurveyIn) -> None:
        ctx = self.ctx
        try:
            ctx.guidance.set_offsets(event.survey.offsets)
        except ValueError as exc:
            ctx.hold_alarm("survey refused", str(exc))
            return
        ctx.clear_alarm("survey refused", f"survey id {event.survey.survey_id} taken")
        ctx.world.survey = event.survey

    # --- set-points -----------------------------------------------------------------------

    def _emit_setpoint(self, now: float) -> None:
        sp = heights.desired_setpoint(self.ctx, now)
        if sp is None:
            return
        sp = self._fence(sp)
        self.ctx.last_sp_s = now
        self.ctx.out.append(SendSetPoint(sp))

    def _fence(self, sp: SetPoint) -> SetPoint:
        fence = self.geofence()
        if fence is None:
            return sp
        sp, alarm = fence.clamp(sp)
        if alarm:
            self.ctx.hold_alarm("geofence", alarm)
        else:
            self.ctx.clear_alarm("geofence", "set-points inside the fence again")
        return sp

    def _flush(self) -> list[Command]:
        return self.ctx.take_out()
