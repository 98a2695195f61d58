"""A small closed world for the mission: a platform on a circle or a line, a kinematic helicopter.

Everything steps on plain ``now`` floats (no clock, no I/O), so a whole cargo run is a test of
a second or two. The helicopter obeys the mission's commands as the autopilots do in outline
(mode, arm, interlock, take-off, set-points with feed-forward, gripper, land, parameters) and
the gripper succeeds only within 0.25 m of the true point at hook height, as the simulator's
does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from bridge.guidance.targeting import GuidanceConfig
from bridge.guidance.track import LinkTiming
from bridge.mission import (
    Arm,
    CommandAck,
    Disarm,
    Event,
    Gripper,
    GripperOutcome,
    Land,
    Mission,
    MissionConfig,
    MotorInterlock,
    OperatorAction,
    ReadParam,
    Record,
    ReturnHome,
    SendSetPoint,
    SetMode,
    StatusIn,
    SurveyIn,
    Takeoff,
    TargetsIn,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehicleParam,
    VehiclePosition,
    VehiclePrearm,
    VehicleText,
)
from bridge.mission.commands import Command, WriteParam
from protocol.geodesy import body_to_ned, local_offset, local_point
from protocol.messages import FLAG_INS_ALIGNED, FLAG_SURVEY_LOADED, Status, Survey, Targets
from protocol.survey import points_from_offsets

LAT0, LON0 = 32.0356, 118.8146
GROUND_ALT = 10.0
DECK_ALT = 11.0
OFFSETS = tuple((f, -6.0) for f in (-0.9, -0.3, 0.3, 0.9)) + tuple(
    (f, 6.0) for f in (-0.9, -0.3, 0.3, 0.9)
)


@dataclass
class Platform:
    """A rigid platform: antenna speed along the heading, constant turn rate."""

    speed_m_s: float = 2.0
    turn_deg_s: float = 0.0
    heading_deg: float = 0.0
    north_m: float = 30.0
    east_m: float = 0.0

    def step(self, dt: float) -> None:
        psi = math.radians(self.heading_deg)
        w = math.radians(self.turn_deg_s)
        if abs(w) < 1e-9:
            self.north_m += self.speed_m_s * math.cos(psi) * dt
            self.east_m += self.speed_m_s * math.sin(psi) * dt
        else:
            r = self.speed_m_s / w
            self.north_m += r * (math.sin(psi + w * dt) - math.sin(psi))
            self.east_m += r * (math.cos(psi) - math.cos(psi + w * dt))
        self.heading_deg += self.turn_deg_s * dt

    def antenna(self) -> tuple[float, float]:
        return local_point(LAT0, LON0, self.north_m, self.east_m)

    def velocity(self) -> tuple[float, float]:
        psi = math.radians(self.heading_deg)
        return self.speed_m_s * math.cos(psi), self.speed_m_s * math.sin(psi)

    def points(self) -> tuple[tuple[float, float], ...]:
        lat, lon = self.antenna()
        return points_from_offsets(lat, lon, self.heading_deg, OFFSETS)

    def point_velocity(self, k: int) -> tuple[float, float]:
        vn, ve = self.velocity()
        w = math.radians(self.turn_deg_s)
        rn, re = body_to_ned(*OFFSETS[k - 1], self.heading_deg)
        return vn - w * re, ve + w * rn

    def targets(self, seq: int) -> Targets:
        vn, ve = self.velocity()
        hdg = (self.heading_deg + 180.0) % 360.0 - 180.0
        return Targets(self.points(), vn, ve, hdg, seq)


@dataclass
class Heli:
    """A kinematic helicopter: follows position set-points with velocity feed-forward."""

    flavor: str = "ardupilot"
    north_m: float = 0.0
    east_m: float = 0.0
    alt_m: float = GROUND_ALT
    vn: float = 0.0
    ve: float = 0.0
    vd: float = 0.0
    armed: bool = False
    mode: str = "STABILIZE"
    interlock: bool = False
    interlock_at: float | None = None
    target: tuple[float, float, float, float, float, float] | None = None
    landing: bool = False
    carrying: int | None = None
    grab_failures: int = 0
    release_failures: int = 0
    silent_gripper: int = 0
    #: The next this many gripper commands are answered (ack and report) ``late_by_s`` late,
    #: ArduPilot's way when ``ardupilot_text``: STATUSTEXT "Gripper load grabbed"/"released".
    late_gripper: int = 0
    late_by_s: float = 0.0
    ardupilot_text: bool = False
    refuse: set[str] = field(default_factory=set)
    #: H_RSC_RUNUP_TIME as the helicopter reports it (None: it does not answer).
    runup_param_s: float | None = 1.0
    #: Its pre-arm checks at a time, reported in SYS_STATUS (None: not reported).
    prearm_ok: Callable[[float], bool] | None = None
    #: The STATUSTEXT sent after a refusal's COMMAND_ACK (ArduPilot's order), by command.
    refusal_text: dict[str, str] = field(default_factory=dict)

    def position(self) -> VehiclePosition:
        lat, lon = local_point(LAT0, LON0, self.north_m, self.east_m)
        return VehiclePosition(lat, lon, self.alt_m, self.vn, self.ve, self.vd)

    def step(self, dt: float) -> None:
        if self.landing:
            self.vn = self.ve = 0.0
            self.vd = 1.0
            self.alt_m = max(GROUND_ALT, self.alt_m - dt)
            if self.alt_m <= GROUND_ALT:
                self.armed, self.landing, self.vd = False, False, 0.0
        elif self.target is not None and self.armed:
            tn, te, ta, fn, fe, fd = self.target
            k = 3.0
            self.vn = fn + k * (tn - self.north_m)
            self.ve = fe + k * (te - self.east_m)
            self.vd = fd - k * (ta - self.alt_m)
            sp = math.hypot(self.vn, self.ve)
            if sp > 8.0:
                self.vn, self.ve = self.vn * 8.0 / sp, self.ve * 8.0 / sp
        self.north_m += self.vn * dt
        self.east_m += self.ve * dt
        self.alt_m -= self.vd * dt


@dataclass
class World:
    """Platform, helicopter and mission, stepped at 20 Hz; knobs for every failure."""

    mission: Mission
    platform: Platform
    heli: Heli
    now: float = 0.0
    dt: float = 0.05
    seq: int = 0
    records: list[Record] = field(default_factory=list)
    commands: list[Command] = field(default_factory=list)
    targets_off: Callable[[float], bool] = lambda t: False
    heartbeat_off: Callable[[float], bool] = lambda t: False
    platform_fix: Callable[[float], int] = lambda t: 6
    spoof_at: set[int] = field(default_factory=set)
    pending: list[Event] = field(default_factory=list)
    later: list[tuple[float, Event]] = field(default_factory=list)

    def status(self) -> Status:
        lat, lon = self.platform.antenna()
        flags = FLAG_INS_ALIGNED | FLAG_SURVEY_LOADED
        fix = self.platform_fix(self.now)
        return Status(lat, lon, DECK_ALT + 1.0, LAT0, LON0, 0, fix, 20, 0.7, flags, 7)

    def events(self) -> list[Event]:
        evs: list[Event] = self.pending
        self.pending = []
        evs += [ev for t, ev in self.later if t <= self.now]
        self.later = [(t, ev) for t, ev in self.later if t > self.now]
        tick = round(self.now / self.dt)
        if not self.targets_off(self.now):
            self.seq = (self.seq + 1) % 256
            t = self.platform.targets(self.seq)
            if tick in self.spoof_at:
                pts = tuple((lat + 0.001, lon) for lat, lon in t.points)
                t = replace(t, points=pts)
            evs.append(TargetsIn(t, self.now))
        if tick % 4 == 0:
            evs.append(StatusIn(self.status()))
        if not self.heartbeat_off(self.now):
            evs.append(self.heli.position())
            if tick % 20 == 0:
                evs += [
                    VehicleHeartbeat(self.heli.armed, self.heli.mode),
                    VehicleGps(3, 12),
                    VehicleEkf(True),
                ]
                if self.heli.prearm_ok is not None:
                    evs.append(VehiclePrearm(self.heli.prearm_ok(self.now)))
        return evs

    def run(self, until: Callable[[World], bool], max_s: float = 400.0) -> None:
        end = self.now + max_s
        while not until(self) and self.now < end:
            self.step()
        assert until(self), f"condition not met by t={self.now:.1f}, phase {self.mission.phase}"

    def step(self) -> None:
        self.platform.step(self.dt)
        self.heli.step(self.dt)
        self.now = round(self.now + self.dt, 6)
        out = self.mission.step(self.now, self.events())
        self.commands += out
        for cmd in out:
            self.apply(cmd)

    def apply(self, cmd: Command) -> None:
        h = self.heli
        match cmd:
            case Record():
                self.records.append(cmd)
            case SetMode() if "mode" in h.refuse:
                self.pending.append(CommandAck("mode", False, "MAV_RESULT 2"))
            case SetMode(mode="guided"):
                h.mode = "GUIDED" if h.flavor == "ardupilot" else "OFFBOARD"
            case SetMode():
                h.mode = cmd.mode.upper()
            case Arm():
                ok = not (h.flavor == "ardupilot" and h.interlock) and "arm" not in h.refuse
                h.armed = h.armed or ok
                self.pending.append(CommandAck("arm", ok, "" if ok else "MAV_RESULT 4"))
                if not ok and "arm" in h.refusal_text:
                    self.pending.append(VehicleText(h.refusal_text["arm"], 2))
            case Disarm():
                h.armed = False
            case MotorInterlock():
                h.interlock = cmd.enabled
                h.interlock_at = self.now if cmd.enabled else None
                self.pending.append(CommandAck("interlock", True))
                if cmd.enabled:
                    self.pending.append(VehicleText("Heli: rotor runup started"))
            case Takeoff():
                ok = "takeoff" not in self.heli.refuse
                self.pending.append(CommandAck("takeoff", ok))
                if ok:
                    h.target = (h.north_m, h.east_m, GROUND_ALT + cmd.alt_m, 0.0, 0.0, 0.0)
            case ReadParam(name="H_RSC_RUNUP_TIME") if h.runup_param_s is not None:
                self.pending.append(VehicleParam(cmd.name, h.runup_param_s))
            case WriteParam():  # PX4's failsafes (bridge.mission.px4_params): echoed back
                self.pending.append(VehicleParam(cmd.name, cmd.value))
            case SendSetPoint():
                sp = cmd.setpoint
                n, e = local_offset(LAT0, LON0, sp.lat_deg, sp.lon_deg)
                h.target = (n, e, sp.alt_m, sp.v_north_m_s, sp.v_east_m_s, sp.v_down_m_s)
            case Gripper():
                answer: list[Event] = [CommandAck("gripper", True)]
                if h.silent_gripper > 0:
                    h.silent_gripper -= 1
                else:
                    answer.append(self.gripper(cmd.grab))
                if h.late_gripper > 0:
                    h.late_gripper -= 1
                    self.later += [(self.now + h.late_by_s, ev) for ev in answer]
                else:
                    self.pending += answer
            case Land():
                h.landing = True
                h.mode = "LAND"
                self.pending.append(CommandAck("land", True))
            case ReturnHome():
                h.target = (0.0, 0.0, h.alt_m, 0.0, 0.0, 0.0)
                h.landing = True  # the stand-in RTL: straight down where it is
                self.pending.append(CommandAck("return", True))
            case _:
                pass

    def hook_error(self, k: int) -> tuple[float, float, float]:
        """(horizontal distance, hook height above deck, relative speed) to true point k."""
        lat, lon = self.platform.points()[k - 1]
        pos = self.heli.position()
        dn, de = local_offset(lat, lon, pos.lat_deg, pos.lon_deg)
        hook = pos.alt_m - self.mission.cfg.guidance.hook_length_m - DECK_ALT
        pvn, pve = self.platform.point_velocity(k)
        return math.hypot(dn, de), hook, math.hypot(self.heli.vn - pvn, self.heli.ve - pve)

    def gripper(self, grab: bool) -> Event:
        leg = self.mission.leg
        assert leg is not None
        dist, hook, rel = self.hook_error(leg.point)
        ok = dist < 0.25 and abs(hook - 0.3) < 0.25 and rel < 0.3
        if grab and ok and self.heli.grab_failures > 0:
            self.heli.grab_failures -= 1
            ok = False
        if grab:
            if ok:
                self.heli.carrying = leg.bucket
            if self.heli.ardupilot_text and ok:
                return VehicleText("Gripper load grabbed")
            return GripperOutcome("grab", ok, f"d={dist:.2f} hook={hook:.2f}")
        delivered = ok and self.heli.carrying == leg.bucket
        if self.heli.release_failures > 0:
            self.heli.release_failures -= 1
            delivered = False
        self.heli.carrying = None
        return GripperOutcome("release", delivered, f"d={dist:.2f}")

    def operator(self, kind: str) -> None:
        """An operator action, delivered with the next step."""
        self.pending.append(OperatorAction(kind))  # type: ignore[arg-type]

    def names(self, kind: str | None = None) -> list[str]:
        return [r.name for r in self.records if kind is None or r.kind == kind]

    def states(self) -> list[str]:
        return self.names("state")


def make_config(**kw: Any) -> MissionConfig:
    # This world's kinematic helicopter hangs a 2 m hook (the rig's default is bridge.rig's).
    guidance = GuidanceConfig(timing=LinkTiming(platform_baud=None, lead_s=0.0), hook_length_m=2.0)
    base: dict[str, Any] = {
        "guidance": guidance,
        "runup_s": 3.0,
        "deck_alt_m": DECK_ALT,
        "fence_radius_m": 1000.0,
    }
    base.update(kw)
    return MissionConfig(**base)


def make_world(flavor: str = "ardupilot", turn_deg_s: float = 0.0, **kw: Any) -> World:
    mission = Mission(make_config(flavor=flavor, **kw))
    world = World(mission, Platform(turn_deg_s=turn_deg_s), Heli(flavor=flavor))
    mission.handle(SurveyIn(Survey(7, OFFSETS)), 0.0)
    return world
