"""The truth of a flight flown by processes apart: the true hook against the true point.

A flight on the production path has three clocks in three processes: the vehicle's boot
clock (SIMSTATE, the simulator's true position, taken with the ``time_boot_ms`` of the
ATTITUDE sent just before it in the same pass, as ArduPilot's EXTRA1 stream and
``deckhand sim heli`` both send them), the platform simulator's clock and the bridge's. The
bridge's own recording (its SQLite file) ties them together without a wall clock:

- vehicle to bridge: every GLOBAL_POSITION_INT the bridge recorded carries the vehicle's
  ``time_boot_ms`` and the bridge's arrival stamp; the least difference over a sliding window
  is the offset (arrivals are only ever late; the window follows a SITL that keeps 5.01x for
  5x);
- platform to bridge: the platform is deterministic for its course, speed, GPS and seed, so
  ``PlatformTruth`` replays it in this process, finds the recorded TARGETS frames among the
  replayed ones (sequence, velocity and heading must all agree, else ``TruthError``), and the
  least difference between recorded arrival and replayed delivery is the offset (both clocks
  run at exactly ``--speedup`` times the monotonic clock).

The true points are the replayed car's pose, interpolated between its 200 Hz steps, put in
the vehicle's home frame as the cargo model does (``flat_earth_offset``). The low phases
(descend, grab, release) are the bridge's own state records, the DO_GRIPPER instants its
recorded outgoing bytes.

PX4's SIH sends its truth (HIL_STATE_QUATERNION, the vehicle's body) with ``time_usec`` 0:
no vehicle clock to tie. ``judge_truth`` takes its samples stamped on arrival on this
machine's clock, which the bridge's records are on too (epoch seconds from the monotonic
clock at ``--speedup 1``), so the vehicle offset is 0; its height is the truth's.
"""

from __future__ import annotations

import copy
import json
import math
import re
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.decoder import Decoder
from protocol.geodesy import flat_earth_offset
from protocol.messages import Targets
from sim_vehicle.heli.cargo import GRAB_RADIUS_M, MAX_REL_SPEED_M_S, PLACE_RADIUS_M
from sim_vehicle.platform.cli_run import PlatformOptions, prepare
from sim_vehicle.platform.world import PlatformSim
from sim_vehicle.radio import Radio

LOW_PHASES = ("descend", "grab", "release")
HANDLE_M, HANDLE_TOL_M = 0.3, 0.2  # the cargo model's defaults (sim_vehicle/heli/cargo.py)
ENVELOPE_WINDOW_S = 20.0
GRIPPER = mavlink.MAV_CMD_DO_GRIPPER
RETRY_S = 3.0  # the mission re-sends an unanswered command every command_retry_s (2 s)


class TruthError(RuntimeError):
    """What was heard cannot be put beside the replayed truth."""


@dataclass(frozen=True, slots=True)
class Case:
    """What was flown: the platform's options as ``deckhand sim platform`` was given them."""

    course: str = "line"
    speed_m_s: float = 2.0
    gps: str = "rtk"
    seed: int = 0

    def label(self) -> str:
        return f"{self.course}, {self.speed_m_s:g} m/s, {self.gps.upper()}, seed {self.seed}"


class PlatformTruth:
    """The platform replayed: its TARGETS deliveries and its true points at any time."""

    def __init__(self, case: Case, until_s: float) -> None:
        setup = prepare(
            PlatformOptions(
                gs_urls=("udp:127.0.0.1:9",),
                course=case.course,
                speed_m_s=case.speed_m_s,
                gps=case.gps,
                seed=case.seed,
            )
        )
        self.sim = sim = PlatformSim(setup.config, setup.course, ("gs",))
        radio = Radio(setup.radio)
        poses, frames = [], []
        decoder = Decoder()
        for k in range(int(until_s / sim.dt_s) + 2):
            c = sim.car
            poses.append((c.north_m, c.east_m, c.heading_rad, c.speed_m_s, c.yaw_rate_rad_s))
            for f in sim.step(k * sim.dt_s):
                delivered = radio.send(f.data, f.time_s)
                for m in decoder.feed(f.data):
                    if isinstance(m, Targets) and delivered is not None:
                        frames.append((delivered[0], *_motion(m)))
        self.poses = np.array(poses)
        self.frames = frames
        self._car = copy.copy(sim.car)
        self._body = sim.geometry.points_body()
        self.deck_alt_m = sim.geometry.deck_alt_m

    def point(self, t_s: float, point: int, home: tuple[float, float, float]) -> tuple[float, ...]:
        """(north, east, v_north, v_east) of bucket point 1..8 at platform time ``t_s``, in
        metres from ``home`` (lat, lon, alt) as the cargo model places points."""
        x = t_s / self.sim.dt_s
        k = min(max(int(x), 0), len(self.poses) - 2)
        a, b = self.poses[k], self.poses[k + 1]
        w = x - k
        car = self._car
        car.north_m, car.east_m = a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])
        car.heading_rad = a[2] + w * math.remainder(b[2] - a[2], math.tau)
        car.speed_m_s, car.yaw_rate_rad_s = a[3] + w * (b[3] - a[3]), a[4] + w * (b[4] - a[4])
        f, r = self._body[point - 1]
        lat, lon = self.sim.latlon(*car.body_point(f, r))
        n, e = flat_earth_offset(home[0], home[1], lat, lon)
        return (n, e, *car.body_velocity(f, r))

    def offset_to(self, recorded: Sequence[tuple[float, float, float, float]]) -> float:
        """Bridge time minus platform time: the least of (arrival - replayed delivery) over
        the recorded TARGETS (t_s, v_north, v_east, heading), each found among the replayed
        frames by its motion, in order (the sequence numbers cannot say: the link's SURVEY
        ACKs count in them); a frame lost on the way is skipped."""
        if len(recorded) < 5:
            raise TruthError(f"the bridge recorded {len(recorded)} TARGETS: too few")
        j, best = self._find(recorded[:5]), math.inf
        for rec in recorded:
            stop = min(j + 20, len(self.frames))
            while j < stop and not _same(self.frames[j], rec):
                j += 1
            if j >= stop:
                raise TruthError(f"the recorded frame at {rec[0]:.2f} s is not the replay's")
            best = min(best, rec[0] - self.frames[j][0])
            j += 1
        return best

    def _find(self, first: Sequence[tuple[float, ...]]) -> int:
        for j in range(len(self.frames) - len(first)):
            if all(_same(self.frames[j + i], r) for i, r in enumerate(first)):
                return j
        raise TruthError("the first recorded TARGETS are not among the replayed frames")


def _motion(m: Targets) -> tuple[float, float, float]:
    return round(m.v_north_m_s, 2), round(m.v_east_m_s, 2), round(m.heading_deg, 2)


def _same(frame: tuple[float, ...], rec: tuple[float, ...]) -> bool:
    return all(abs(a - b) < 0.006 for a, b in zip(frame[1:], rec[1:], strict=True))


@dataclass(slots=True)
class Hook:
    """The vehicle's true track (SIMSTATE) in its boot time; its height (GLOBAL_POSITION_INT)."""

    boot_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_boot_s: np.ndarray
    alt_m: np.ndarray
    ekf_lat_deg: np.ndarray  # GLOBAL_POSITION_INT: what the autopilot believes
    ekf_lon_deg: np.ndarray

    @classmethod
    def from_heard(cls, heard: Sequence[tuple[float, str, Any]]) -> Hook:
        track, alts = [], []
        prev: Any = None
        for _, kind, m in heard:
            if kind == "SIMSTATE" and prev is not None and prev.get_type() == "ATTITUDE":
                track.append((prev.time_boot_ms / 1000.0, m.lat / 1e7, m.lng / 1e7))
            elif kind == "GLOBAL_POSITION_INT":
                alts.append((m.time_boot_ms / 1000.0, m.alt / 1000.0, m.lat / 1e7, m.lon / 1e7))
            prev = m
        if len(track) < 2 or len(alts) < 2:
            raise TruthError(f"heard {len(track)} SIMSTATE and {len(alts)} positions: too few")
        t, a = np.array(sorted(track)), np.array(sorted(alts))
        return cls(t[:, 0], t[:, 1], t[:, 2], a[:, 0], a[:, 1], a[:, 2], a[:, 3])

    def at(self, boot_s: float, home: tuple[float, float, float]) -> tuple[float, ...]:
        """(north, east, up from home, v_north, v_east) of the reference point at ``boot_s``."""
        n, e = self._ne(boot_s, home)
        n1, e1 = self._ne(boot_s + 0.1, home)
        n0, e0 = self._ne(boot_s - 0.1, home)
        up = float(np.interp(boot_s, self.alt_boot_s, self.alt_m)) - home[2]
        return n, e, up, (n1 - n0) / 0.2, (e1 - e0) / 0.2

    def ekf_ne(self, boot_s: float, home: tuple[float, float, float]) -> tuple[float, float]:
        """Where the autopilot's estimate put the reference point at ``boot_s``."""
        lat = float(np.interp(boot_s, self.alt_boot_s, self.ekf_lat_deg))
        lon = float(np.interp(boot_s, self.alt_boot_s, self.ekf_lon_deg))
        return flat_earth_offset(home[0], home[1], lat, lon)

    def _ne(self, boot_s: float, home: tuple[float, float, float]) -> tuple[float, float]:
        lat = float(np.interp(boot_s, self.boot_s, self.lat_deg))
        lon = float(np.interp(boot_s, self.boot_s, self.lon_deg))
        return flat_earth_offset(home[0], home[1], lat, lon)


class LowerEnvelope:
    """``offset(x)``: the least of ``y - x`` near ``x`` (per window, interpolated between)."""

    def __init__(self, pairs: Sequence[tuple[float, float]], window_s: float) -> None:
        if not pairs:
            raise TruthError("no time pairs to align the clocks with")
        best: dict[int, tuple[float, float]] = {}
        for x, y in pairs:
            k = int(x // window_s)
            if k not in best or y - x < best[k][1]:
                best[k] = (x, y - x)
        knots = sorted(best.values())
        self.x = np.array([k[0] for k in knots])
        self.d = np.array([k[1] for k in knots])

    def offset(self, x: float) -> float:
        return float(np.interp(x, self.x, self.d))


@dataclass(slots=True)
class GripperCheck:
    """One DO_GRIPPER judged by the cargo rules on the truth at the moment it was sent."""

    action: str  # grab or release
    bucket: int
    point: int
    t_s: float  # the bridge's clock, since the mission started
    distance_m: float
    height_m: float  # hook above the handle (grab) or the deck (release)
    rel_speed_m_s: float

    @property
    def ok(self) -> bool:
        if self.action == "release":
            return self.distance_m <= PLACE_RADIUS_M
        return (
            self.distance_m <= GRAB_RADIUS_M
            and abs(self.height_m) <= HANDLE_TOL_M
            and self.rel_speed_m_s < MAX_REL_SPEED_M_S
        )


@dataclass(slots=True)
class Flown:
    """A finished flight beside its truth: errors in the low phases and the gripper checks."""

    low_errors_m: list[float] = field(default_factory=list)
    #: the same samples' component along the point's motion (negative: the hook lags behind)
    low_along_m: list[float] = field(default_factory=list)
    #: ... and across it (positive: to the right of the motion)
    low_cross_m: list[float] = field(default_factory=list)
    #: the autopilot's estimate minus the truth along the motion (negative: it lags)
    ekf_along_m: list[float] = field(default_factory=list)
    checks: list[GripperCheck] = field(default_factory=list)
    delivered: int = 0


_LEG = re.compile(r"bucket (\d+) point (\d+)")


@dataclass(frozen=True, slots=True)
class Clocks:
    """The bridge's, the vehicle's and the platform's clocks, tied together."""

    vehicle: LowerEnvelope  # bridge t_s - vehicle boot_s, by boot_s
    t0: float  # the bridge's first TARGETS
    platform: float  # (bridge t_s - t0) - platform time

    def boot_of(self, t_s: float) -> float:
        """The vehicle's boot time at bridge time ``t_s`` (the inverse of boot + offset)."""
        b = t_s - float(self.vehicle.d.mean())
        for _ in range(3):
            b = t_s - self.vehicle.offset(b)
        return b

    def platform_of(self, boot_s: float) -> float:
        return float(boot_s + self.vehicle.offset(boot_s) - self.t0 - self.platform)


def judge(
    db: Path,
    heard: Sequence[tuple[float, str, Any]],
    case: Case,
    home: tuple[float, float, float],
    hook_m: float,
) -> Flown:
    """The flight recorded in the bridge's ``db`` and ``heard`` on the vehicle's second port."""
    with sqlite3.connect(db) as conn:
        positions = conn.execute("select time_boot_ms / 1000.0, t_s from vehicle_positions")
        vehicle = LowerEnvelope(positions.fetchall(), ENVELOPE_WINDOW_S)
    return judge_hook(db, Hook.from_heard(heard), vehicle, case, home, hook_m)


def judge_truth(
    db: Path,
    truth: Sequence[tuple[float, float, float, float]],
    case: Case,
    home: tuple[float, float, float],
    hook_m: float,
) -> Flown:
    """A flight on a vehicle whose truth carries no clock of its own (PX4's SIH: its
    HIL_STATE_QUATERNION leaves ``time_usec`` 0): ``truth`` is (epoch arrival, lat, lon, alt
    AMSL) of each sample, stamped on this machine's clock as the bridge stamps its records,
    so the vehicle's clock is the bridge's (offset 0). The height is the truth's; the
    autopilot's estimate is the bridge's recorded GLOBAL_POSITION_INT at the same instants
    (NaN where none are recorded: through MAVSDK; nor are the DO_GRIPPER bytes, so no
    gripper is judged then)."""
    with sqlite3.connect(db) as conn:
        ekf = conn.execute(
            "select t_s, lat_deg, lon_deg from vehicle_positions order by t_s"
        ).fetchall()
    if len(truth) < 2:
        raise TruthError(f"{len(truth)} truth samples: too few")
    t = np.array(sorted(truth))
    if len(ekf) >= 2:
        e = np.array(ekf)
        ekf_lat = np.interp(t[:, 0], e[:, 0], e[:, 1])
        ekf_lon = np.interp(t[:, 0], e[:, 0], e[:, 2])
    else:  # through MAVSDK the bridge records no vehicle positions
        ekf_lat = ekf_lon = np.full(len(t), np.nan)
    hook = Hook(t[:, 0], t[:, 1], t[:, 2], t[:, 0], t[:, 3], ekf_lat, ekf_lon)
    same = LowerEnvelope([(float(t[0, 0]), float(t[0, 0])), (float(t[-1, 0]), float(t[-1, 0]))],
                         ENVELOPE_WINDOW_S)  # fmt: skip
    return judge_hook(db, hook, same, case, home, hook_m)


def judge_hook(
    db: Path,
    hook: Hook,
    vehicle: LowerEnvelope,
    case: Case,
    home: tuple[float, float, float],
    hook_m: float,
) -> Flown:
    """The flight in ``db`` against the vehicle's true track ``hook``, its clock tied to the
    bridge's by ``vehicle`` (bridge t_s - vehicle time, by vehicle time)."""
    targets, rows, raw = _recorded(db)
    t0 = min(r[0] for r in targets)
    truth = PlatformTruth(case, max(r[0] for r in targets) - t0 + 60.0)
    offset = truth.offset_to([(t - t0, vn, ve, h) for t, vn, ve, h in targets])
    clocks = Clocks(vehicle, t0, offset)
    flown = Flown()
    states = [(t, *json_detail(d)) for t, k, d in rows if k == "mission.state"]
    for (t, name, detail), nxt in zip(states, [*states[1:], None], strict=True):
        leg = _LEG.search(detail)
        if name not in LOW_PHASES or leg is None:
            continue
        point = int(leg[2])
        b0 = clocks.boot_of(t)
        b1 = clocks.boot_of(nxt[0]) if nxt else float(hook.boot_s[-1])
        for b in hook.boot_s[(hook.boot_s >= b0) & (hook.boot_s < b1)]:
            _sample(flown, hook, truth.point(clocks.platform_of(b), point, home), float(b), home)
    for t, grab in gripper_commands(raw):
        leg = next((_LEG.search(d) for st, _, d in reversed(states) if st <= t), None)
        if leg is None:
            continue
        b = clocks.boot_of(t)
        pt = truth.point(clocks.platform_of(b), int(leg[2]), home)
        at = ("grab" if grab else "release", int(leg[1]), int(leg[2]), t - states[0][0])
        flown.checks.append(_check(at, hook.at(b, home), pt, truth, home, hook_m))
    flown.delivered = sum(
        1 for _, k, d in rows if k == "mission.info" and json_detail(d)[0] == "release ok"
    )
    return flown


def _recorded(db: Path) -> tuple[list[Any], ...]:
    """The bridge's TARGETS, mission records and outgoing vehicle bytes."""
    with sqlite3.connect(db) as conn:
        return tuple(
            conn.execute(q).fetchall()
            for q in (
                "select t_s, v_north_m_s, v_east_m_s, heading_deg from targets order by id",
                "select t_s, kind, detail from events"
                " where kind in ('mission.state', 'mission.info') order by id",
                "select t_s, data from raw_chunks where link = 'vehicle' and outgoing order by id",
            )
        )


def gripper_commands(raw: Sequence[tuple[float, bytes]]) -> list[tuple[float, bool]]:
    """(bridge time, grab?) of each DO_GRIPPER the bridge sent, from its recorded outgoing
    bytes: the instant the gripper is judged at (the mission may wait in GRAB or RELEASE before
    it sends one, or send none). A repeat of the same action within ``RETRY_S`` of the last is
    a retry, not a new command."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    out: list[tuple[float, bool]] = []
    last: dict[bool, float] = {}
    for t, data in raw:
        for m in parser.parse_buffer(bytes(data)) or []:
            if m.get_type() not in ("COMMAND_LONG", "COMMAND_INT") or m.command != GRIPPER:
                continue
            grab = int(m.param2) == mavlink.GRIPPER_ACTION_GRAB
            if t - last.get(grab, -math.inf) > RETRY_S:
                out.append((t, grab))
            last[grab] = t
    return out


def _sample(
    flown: Flown, hook: Hook, pt: tuple[float, ...], b: float, home: tuple[float, float, float]
) -> None:
    """One low-phase sample: the error, its parts along and across the motion, the EKF's."""
    hn, he, *_ = hook.at(b, home)
    pn, pe, vn, ve = pt
    flown.low_errors_m.append(math.hypot(hn - pn, he - pe))
    speed = math.hypot(vn, ve)
    if speed < 0.1:
        return
    un, ue = vn / speed, ve / speed
    flown.low_along_m.append((hn - pn) * un + (he - pe) * ue)
    flown.low_cross_m.append(-(hn - pn) * ue + (he - pe) * un)
    en, ee = hook.ekf_ne(b, home)
    flown.ekf_along_m.append((en - hn) * un + (ee - he) * ue)


def _check(
    at: tuple[str, int, int, float],
    ref: tuple[float, ...],
    pt: tuple[float, ...],
    truth: PlatformTruth,
    home: tuple[float, float, float],
    hook_m: float,
) -> GripperCheck:
    """``at``: (action, bucket, point, mission time); ``ref`` the reference point's truth."""
    hn, he, up, hvn, hve = ref
    deck_up = truth.deck_alt_m - home[2]
    height = up - hook_m - deck_up - (HANDLE_M if at[0] == "grab" else 0.0)
    distance = math.hypot(hn - pt[0], he - pt[1])
    return GripperCheck(*at, distance, height, math.hypot(hvn - pt[2], hve - pt[3]))


def json_detail(detail: str) -> tuple[str, str]:
    """(name, detail) of a mission record's JSON detail."""
    d = json.loads(detail)
    return d["name"], d.get("detail", "")
