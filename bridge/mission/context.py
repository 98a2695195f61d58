"""Everything the mission knows and remembers, in one typed object the phase handlers share.

``MissionContext`` replaces the attributes the old class chain spread over five classes: the
phase and its timers, the world as heard, the legs, the hook's ramp, the anchors, the
failsafes' latches and the output list. It carries only data and the few verbs every phase
uses (record a note or an alarm, retry a command, time in phase); which phase follows which is
in ``bridge.mission.table``, what each phase does in ``bridge.mission.phases.<phase>``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from bridge.guidance.hook_error import HookErrorGate
from bridge.guidance.targeting import Guidance
from bridge.mission.alarms import AlarmSet
from bridge.mission.commands import Command, MotorInterlock, Record, RecordKind
from bridge.mission.config import MissionConfig
from bridge.mission.events import GripperAction, VehiclePosition
from bridge.mission.phases import Leg, MissionReport, Phase, legs_for
from bridge.mission.state import World

if TYPE_CHECKING:
    from bridge.mission.triggers import Transition, Trigger


@dataclass(frozen=True, slots=True)
class GripperSent:
    """A DO_GRIPPER the mission sent: which action, on which leg (and bucket), when."""

    action: GripperAction
    leg_index: int
    bucket: int
    sent_s: float


@dataclass(slots=True)
class Refusal:
    """A command the vehicle refused (COMMAND_ACK not accepted) and the autopilot's reason: the
    STATUSTEXT that arrived around the refusal ("Arm: Accels inconsistent"), once known."""

    command: str
    result: str  # "MAV_RESULT 4"
    at_s: float
    reason: str = ""

    @property
    def prearm(self) -> bool:
        """A pre-arm check failed ("PreArm: ...", or "Arm: ..." when checked at the arm)."""
        return self.reason.startswith(("PreArm", "Arm:"))

    def line(self) -> str:
        return f"{self.reason} ({self.result})" if self.reason else self.result


@dataclass(slots=True)
class PrearmWait:
    """ARMING after a pre-arm refusal: the next attempt waits for the pre-arm checks to pass."""

    since_s: float
    saw_failing: bool = False


@dataclass(slots=True)
class MissionContext:
    """The mission's data. Phase handlers read and change it; only ``table.go`` sets ``phase``."""

    cfg: MissionConfig
    guidance: Guidance
    table: Mapping[tuple[Phase, Trigger], Transition]
    world: World = field(default_factory=World)
    # --- the phase
    phase: Phase = Phase.IDLE
    phase_since: float = 0.0
    now: float = 0.0
    out: list[Command] = field(default_factory=list)
    report: MissionReport = field(default_factory=MissionReport)
    alarms: AlarmSet = field(default_factory=AlarmSet)
    progress_s: float = 0.0  # the last progress (``bridge.mission.waiting``)
    closest_m: float | None = None  # in a phase that flies somewhere: the least distance to go
    legs: tuple[Leg, ...] = ()
    leg_index: int = 0
    airborne: bool = False
    home: VehiclePosition | None = None
    # --- command retries in the current phase
    sent_at: float | None = None
    tries: int = 0
    # --- refusals (bridge.mission.refusals): waiting for their STATUSTEXT, and the last one
    refusals: list[Refusal] = field(default_factory=list)
    last_refusal: Refusal | None = None
    prearm_wait: PrearmWait | None = None
    interlock_sent: bool | None = None  # the last MotorInterlock sent: enabled or not
    # --- ground phases
    runup_done: bool = False
    params_at: float | None = None
    params_confirmed: bool = False  # PX4's failsafe parameters read back (``px4_params``)
    autopilot_return: bool = False  # RETURNING flown by the autopilot's RTL, not set-points
    preflight_seen: tuple[str, ...] = ()
    streams_at: float | None = None
    # --- heights and anchors
    hook_cmd_m: float = 0.0
    v_down_m_s: float = 0.0
    ramp_at: float | None = None
    anchor: tuple[float, float] | None = None
    climb_first: bool = False
    climb_point: int | None = None
    # --- legs, hold, landing
    align_since: float | None = None
    # --- at the deck: since when the hook is within the place tolerance; the gripper command
    cargo_since: float | None = None
    #: The set-point's trim over the point, (forward_m, right_m) of the platform's heading.
    trim_m: tuple[float, float] = (0.0, 0.0)
    trim_at: float | None = None
    gripper_sent_s: float | None = None
    #: What the current phase waits for ("" when nothing): the reason of a refusal.
    waiting: str = ""
    resume_to: Phase = Phase.TRANSIT
    attempts: dict[int, int] = field(default_factory=dict)
    land_acked: bool = False
    # --- the gripper command awaiting its report (bridge.mission.gripper_reports)
    gripper_sent: GripperSent | None = None
    late_grab: GripperSent | None = None
    # --- failsafe latches (the alarms themselves are held in ``alarms``)
    vehicle_lost: bool = False
    stale_alarmed: bool = False
    missing_handled: bool = False
    hook_error_noted: bool = False
    last_sp_s: float = -1e9

    hook_gate: HookErrorGate = field(init=False)

    def __post_init__(self) -> None:
        if not self.legs:
            self.legs = legs_for(self.cfg.buckets)
        self.hook_gate = HookErrorGate(self.cfg.descent_gate)

    @property
    def leg(self) -> Leg | None:
        """The leg being flown (None when all are done)."""
        return self.legs[self.leg_index] if self.leg_index < len(self.legs) else None

    @property
    def ardupilot(self) -> bool:
        return self.cfg.flavor == "ardupilot"

    @property
    def follow(self) -> bool:
        return self.cfg.control == "follow"

    def record(self, kind: RecordKind, name: str, detail: str = "") -> None:
        self.out.append(Record(self.now, kind, name, detail))

    def alarm(self, name: str, detail: str = "") -> None:
        """A momentary alarm (a grab failed, a bucket skipped): one episode, never active."""
        self._alarm_record(self.alarms.moment(self.now, name, detail))

    def hold_alarm(self, name: str, detail: str = "") -> None:
        """Raise the alarm for a condition, once; while it stays active only its cause changes."""
        self._alarm_record(self.alarms.hold(self.now, name, detail))

    def clear_alarm(self, name: str, detail: str = "") -> None:
        """The condition is over: its alarm's one ``cleared`` record (nothing if not active)."""
        rec = self.alarms.clear(self.now, name, detail)
        if rec is not None:
            self.out.append(rec)

    def _alarm_record(self, rec: Record | None) -> None:
        if rec is not None:
            self.out.append(rec)
            self.report.alarms += 1

    def note(self, name: str, detail: str = "") -> None:
        self.record("info", name, detail)

    def retry(self, *commands: Command) -> bool:
        """Send ``commands`` now and again every retry period; False once attempts run out."""
        if self.sent_at is not None and self.now - self.sent_at < self.cfg.command_retry_s:
            return True
        if self.tries >= self.cfg.command_attempts:
            return False
        self.tries += 1
        self.sent_at = self.now
        self.out.extend(commands)
        return True

    def take_out(self) -> list[Command]:
        """The step's commands, handed over (the list starts empty again); the last motor
        interlock asked for is remembered, so its acknowledgement can be read."""
        out, self.out = self.out, []
        for cmd in out:
            if isinstance(cmd, MotorInterlock):
                self.interlock_sent = cmd.enabled
        return out

    def sent_gripper(self, action: GripperAction) -> None:
        """Remember a gripper command as it is sent, for its report to be matched to it."""
        leg = self.leg
        if leg is not None:
            self.gripper_sent = GripperSent(action, self.leg_index, leg.bucket, self.now)

    def since(self) -> float:
        """Time spent in the current phase."""
        return self.now - self.phase_since
