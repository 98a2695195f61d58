"""Safety gates between the platform link and the helicopter.

- ``JumpGate``: each TARGETS frame is held against the dead-reckoned platform track
  (``track.Track``), not against the last frame. A frame whose points, velocity or heading are
  further from where the track puts them than a tolerance that grows with time only (never
  with the number of frames) is rejected; the track follows accepted frames within budgets
  per second. Rejections open a disagreement *episode* (one alarm); it ends when no frame has
  been rejected for ``quiet_s``, or when the rejected frames have agreed among themselves, as
  a new track, for ``settle_s`` while the old track heard nothing: then the gate re-anchors on
  the new track (a genuine survey change, an RTK re-fix). A corrupted or spoofed frame must
  not throw the helicopter across the field, and a stream of frames each shifted a little
  further must not walk it.
- ``Geofence``: no set-point leaves a cylinder around the take-off point (a radius and a
  maximum height above the take-off altitude); one that would is clamped to its edge
  (``clamp``, the mission's), and ``outside`` says why one is not inside (the pilot's output
  guard, the last check before a set-point is sent).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Final

from bridge.guidance.setpoint import SetPoint
from bridge.guidance.track import Budget, Residual, Track
from protocol.geodesy import local_offset, local_point
from protocol.messages import Targets

#: What ``Geofence.outside`` allows past the edge: a clamped set-point sits on it, and the wire
#: rounds a latitude to 1e-7 degrees (1.1 cm).
FENCE_SLACK_M = 0.05
#: How many accepted frames' residuals the jump gate keeps (3 s at 20 Hz) for the descent gate.
RESIDUALS_KEPT = 60


@dataclass(frozen=True, slots=True)
class GateConfig:
    """How the jump gate judges a frame against the platform's track (defaults and why).

    - ``velocity_uncertainty_m_s`` (0.5): how fast the track may drift from dead reckoning,
      and the growth of the position tolerance per second of silence. Genuine frames sit on
      their own velocity to centimetres (RTK), so 0.5 m/s leaves room for a GPS latency
      error and slow bias wander, and is a tenth of the platform's maximum speed.
    - ``max_accel_m_s2`` (2.5): the platform's hardest braking or acceleration (a quarter
      of g; the simulated car brakes at 2 m/s^2). Velocity tolerance and the track's velocity
      follow at this rate; the position tolerance grows by ``max_accel * dt^2 / 2``.
    - ``growth_cap_m`` (10): the most the position tolerance grows in a silence (two seconds
      at 5 m/s); beyond that a gap is bridged only by settling.
    - ``velocity_margin_m_s`` (0.5): the frames' velocity noise (0.01-0.1 m/s) with room.
    - ``heading_margin_deg`` (2): ten times an INS heading's noise and bias (0.05, 0.15 deg),
      yet small enough that a frame's heading cannot swing the yaw or the points' arms far.
    - ``turn_uncertainty_deg_s`` (20), ``max_turn_accel_deg_s2`` (60),
      ``turn_time_constant_s`` (0.2): how fast the track's heading and turn-rate estimate may
      follow the frames (a car steering from straight to full lock reaches about 25 deg/s in
      half a second).
    - ``settle_s`` (3): how long rejected frames must agree among themselves, with the old
      track silent, before the gate re-anchors on them: longer than a burst of spoofed
      frames, shorter than ``target_missing_s`` (5 s) so a genuine change does not end in a
      hold.
    - ``quiet_s`` (1): an episode ends after this long without a rejected frame (20 genuine
      frames agreeing); sporadic spoofed frames closer together stay one episode, one alarm.
    - ``fix_margins_m``: the position margin by the platform's GPS fix type (STATUS), never
      below ``margin_m``; unknown fix types take the widest. RTK float (6-15 cm of white
      noise) keeps 1 m; DGPS (25 cm) and 3D GPS (60 cm) take about six times their noise:
      at four times, a 20 Hz stream of genuine frames had one rejected every few minutes,
      each a false ``target jump`` alarm, while no descent is made on such a fix anyway.
    """

    velocity_uncertainty_m_s: float = 0.5
    max_accel_m_s2: float = 2.5
    growth_cap_m: float = 10.0
    velocity_margin_m_s: float = 0.5
    heading_margin_deg: float = 2.0
    turn_uncertainty_deg_s: float = 20.0
    max_turn_accel_deg_s2: float = 60.0
    turn_time_constant_s: float = 0.2
    settle_s: float = 3.0
    quiet_s: float = 1.0
    fix_margins_m: tuple[tuple[int, float], ...] = ((6, 0.0), (5, 1.0), (4, 1.5), (3, 3.5))

    def __post_init__(self) -> None:
        for name in self.__slots__:
            value = getattr(self, name)
            if name != "fix_margins_m" and not (math.isfinite(value) and value > 0):
                raise ValueError(f"gate config: {name} must be positive, got {value!r}")

    def budget(self) -> Budget:
        return Budget(
            self.velocity_uncertainty_m_s,
            self.max_accel_m_s2,
            self.turn_uncertainty_deg_s,
            self.max_turn_accel_deg_s2,
            self.turn_time_constant_s,
        )

    def fix_margin_m(self, fix_type: int | None) -> float:
        if fix_type is None:
            return 0.0
        margins = dict(self.fix_margins_m)
        return margins.get(fix_type, max(margins.values(), default=0.0))


@dataclass(frozen=True, slots=True)
class GateVerdict:
    """Whether a frame passed; an alarm text when it opened an episode; a note when one ended."""

    accepted: bool
    alarm: str = ""
    note_name: str = ""
    note: str = ""


@dataclass(frozen=True, slots=True)
class Episode:
    """A run of rejected frames: when it began, the last rejection, how many, the last accept."""

    start_s: float
    last_reject_s: float
    rejected: int = 1
    last_accept_s: float | None = None


class JumpGate:
    """Rejects frames that disagree with the platform's dead-reckoned track.

    ``max_speed_m_s`` is the platform's maximum speed; ``margin_m`` the position tolerance
    with no time elapsed. Times are the frames' fix times, passed in.
    """

    def __init__(
        self, max_speed_m_s: float = 5.0, margin_m: float = 0.5, config: GateConfig | None = None
    ) -> None:
        self.max_speed_m_s = max_speed_m_s
        self.margin_m = margin_m
        self.config = config or GateConfig()
        self.track: Track | None = None
        self.episode: Episode | None = None
        self._candidate: tuple[float, Track] | None = None
        self._offsets: tuple[tuple[float, float], ...] = ()
        self._fix_type: int | None = None
        self.rejected = 0
        self.episodes = 0
        #: (fix time, worst point's distance from the track) of the accepted frames: how well
        #: the track predicted each one (``hook_error.HookErrorGate`` reads them).
        self.residuals: deque[tuple[float, float]] = deque(maxlen=RESIDUALS_KEPT)

    # --- what the gate is told -------------------------------------------------------------

    def set_offsets(self, offsets: Sequence[tuple[float, float]]) -> None:
        """The survey's body offsets: the track keeps its points and refits its antenna."""
        self._offsets = tuple(offsets)
        if self.track is not None and self._offsets:
            self.track = self.track.with_arms(self._offsets)
        self._candidate = None

    def set_fix_type(self, fix_type: int | None) -> None:
        """The platform's GPS fix type (from STATUS): a poorer fix widens the margin."""
        self._fix_type = fix_type

    @property
    def position_margin_m(self) -> float:
        return max(self.margin_m, self.config.fix_margin_m(self._fix_type))

    def disagreeing(self, time_s: float) -> bool:
        """An episode is open: a frame was rejected less than ``quiet_s`` ago."""
        ep = self.episode
        return ep is not None and time_s - ep.last_reject_s < self.config.quiet_s

    def disagreement_s(self, time_s: float) -> float:
        """How long the open episode's rejections have gone on (0 when none is open)."""
        ep = self.episode
        return ep.last_reject_s - ep.start_s if ep is not None and self.disagreeing(time_s) else 0.0

    # --- the check -------------------------------------------------------------------------

    def check(self, targets: Targets, time_s: float) -> GateVerdict:
        """Accept (and follow) or reject the frame taken at ``time_s``."""
        note_name, note = self._lapse(time_s)
        if not _finite(targets):
            return self._reject(targets, time_s, "a value is not finite", note_name, note, False)
        track = self.track
        if track is None:
            self.track = Track.start(targets, time_s, self._offsets)
            return GateVerdict(True, "", note_name, note)
        growth_s = time_s - track.time_s
        if self.episode is not None:  # no growth while frames keep being rejected
            growth_s = min(growth_s, max(self.episode.start_s - track.time_s, 0.0))
        res = track.predicted(time_s).residual(targets)
        why = self._disagreement(res, targets, growth_s)
        if why:
            return self._reject(targets, time_s, why, note_name, note, True)
        self.track = track.corrected(targets, time_s, self.config.budget())
        self.residuals.append((time_s, res.position_m))
        if self.episode is not None:
            self.episode = replace(self.episode, last_accept_s=time_s)
        return GateVerdict(True, "", note_name, note)

    def reset(self) -> None:
        self.track = None
        self.episode = None
        self._candidate = None
        self.residuals.clear()

    # --- inside ----------------------------------------------------------------------------

    def _disagreement(self, res: Residual, targets: Targets, h: float) -> str:
        """Why a frame disagrees with a track ``h`` seconds after its last accepted frame."""
        c = self.config
        h = max(h, 0.0)
        grow = min(c.velocity_uncertainty_m_s * h + c.max_accel_m_s2 * h * h / 2, c.growth_cap_m)
        allowed = self.position_margin_m + grow
        if res.position_m > allowed:
            return (
                f"points jumped {res.position_m:.1f} m from the track in {h:.2f} s "
                f"(at most {allowed:.1f} m plausible)"
            )
        speed = math.hypot(targets.v_north_m_s, targets.v_east_m_s)
        if speed > self.max_speed_m_s + c.velocity_margin_m_s:
            return f"speed {speed:.1f} m/s, over the platform's {self.max_speed_m_s:.1f} m/s"
        v_allowed = c.velocity_margin_m_s + min(c.max_accel_m_s2 * h, 2 * self.max_speed_m_s)
        if res.velocity_m_s > v_allowed:
            return (
                f"velocity {res.velocity_m_s:.1f} m/s off the track's "
                f"(at most {v_allowed:.1f} m/s plausible)"
            )
        turn = min(c.turn_uncertainty_deg_s * h + c.max_turn_accel_deg_s2 * h * h / 2, 180.0)
        h_allowed = c.heading_margin_deg + turn
        if res.heading_deg > h_allowed:
            return f"heading {res.heading_deg:.1f} deg off the track's (at most {h_allowed:.1f})"
        return ""

    def _lapse(self, time_s: float) -> tuple[str, str]:
        """End an episode whose rejections stopped ``quiet_s`` ago; its note."""
        ep = self.episode
        if ep is None or self.disagreeing(time_s):
            return "", ""
        self.episode, self._candidate = None, None
        span = ep.last_reject_s - ep.start_s
        return "targets agree again", f"{ep.rejected} frames rejected over {span:.1f} s"

    def _reject(
        self, targets: Targets, time_s: float, why: str, note_name: str, note: str, usable: bool
    ) -> GateVerdict:
        self.rejected += 1
        alarm = ""
        ep = self.episode
        if ep is None:
            self.episodes += 1
            self.episode = Episode(time_s, time_s)
            alarm = (
                f"targets disagree with the platform's track: {why}; frames rejected, no "
                f"descent, until they agree again or hold a new track for "
                f"{self.config.settle_s:.0f} s"
            )
        else:
            self.episode = replace(
                ep, last_reject_s=max(ep.last_reject_s, time_s), rejected=ep.rejected + 1
            )
        if usable and self._settled(targets, time_s):
            return self._reanchor(alarm)
        return GateVerdict(False, alarm, note_name, note)

    def _settled(self, targets: Targets, time_s: float) -> bool:
        """Follow the rejected frames' own track; True once it has held for ``settle_s``."""
        cand = self._candidate
        if cand is not None:
            since, track = cand
            res = track.predicted(time_s).residual(targets)
            if not self._disagreement(res, targets, time_s - track.time_s):
                self._candidate = (since, track.corrected(targets, time_s, self.config.budget()))
            else:
                cand = None
        if cand is None:
            self._candidate = (time_s, Track.start(targets, time_s, self._offsets))
        since = self._candidate[0] if self._candidate else time_s
        ep = self.episode
        old_heard = ep is not None and ep.last_accept_s is not None and ep.last_accept_s >= since
        return time_s - since >= self.config.settle_s and not old_heard

    def _reanchor(self, alarm: str) -> GateVerdict:
        assert self._candidate is not None and self.episode is not None
        since, track = self._candidate
        ep = self.episode
        self.track, self.episode, self._candidate = track, None, None
        detail = (
            f"the rejected frames held one track for {track.time_s - since:.1f} s "
            f"({ep.rejected} rejected): re-anchored on it, the set-point glides there"
        )
        return GateVerdict(True, alarm, "targets re-anchored", detail)


def max_jump_m(a: Targets, b: Targets) -> float:
    """The largest horizontal distance any of the eight points moved between two frames."""
    worst = 0.0
    for (lat0, lon0), (lat1, lon1) in zip(a.points, b.points, strict=False):
        dn, de = local_offset(lat0, lon0, lat1, lon1)
        worst = max(worst, math.hypot(dn, de))
    return worst


def _finite(t: Targets) -> bool:
    values = [t.v_north_m_s, t.v_east_m_s, t.heading_deg]
    values += [x for p in t.points for x in p]
    return all(math.isfinite(v) for v in values)


@dataclass(frozen=True, slots=True)
class Geofence:
    """A cylinder around the take-off point: ``radius_m`` across, ``max_height_m`` above it."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    radius_m: float = 100.0
    max_height_m: float = 30.0

    def clamp(self, sp: SetPoint) -> tuple[SetPoint, str]:
        """The set-point inside the fence, and an alarm text when it had to be moved."""
        problems: list[str] = []
        dn, de = local_offset(self.lat_deg, self.lon_deg, sp.lat_deg, sp.lon_deg)
        dist = math.hypot(dn, de)
        if dist > self.radius_m:
            k = self.radius_m / dist
            lat, lon = local_point(self.lat_deg, self.lon_deg, dn * k, de * k)
            sp = sp.moved(lat, lon)
            problems.append(f"{dist:.1f} m from take-off (fence {self.radius_m:.0f} m)")
        ceiling = self.alt_m + self.max_height_m
        if sp.alt_m > ceiling:
            problems.append(f"{sp.alt_m - self.alt_m:.1f} m high (fence {self.max_height_m:.0f} m)")
            sp = replace(sp, alt_m=ceiling, v_down_m_s=max(sp.v_down_m_s, 0.0))
        if not problems:
            return sp, ""
        return sp, "set-point clamped to the geofence: " + ", ".join(problems)

    def outside(self, sp: SetPoint, slack_m: float = FENCE_SLACK_M) -> str:
        """Why ``sp`` is not inside the fence ("" when it is), allowing ``slack_m`` of rounding.

        The fence has a floor here, as far below the take-off point as its ceiling is above (the
        mission never asks for one so low; a bad altitude would). A fence whose own values are
        not finite contains nothing.
        """
        edges = (self.lat_deg, self.lon_deg, self.alt_m, self.radius_m, self.max_height_m)
        if not all(math.isfinite(v) for v in edges):
            return "the geofence is not finite"
        if not (abs(sp.lat_deg) <= 90.0 and abs(sp.lon_deg) <= 180.0):
            return "not a position"
        dn, de = local_offset(self.lat_deg, self.lon_deg, sp.lat_deg, sp.lon_deg)
        dist = math.hypot(dn, de)
        if not dist <= self.radius_m + slack_m:
            return f"{dist:.1f} m from take-off (fence {self.radius_m:.0f} m)"
        height = sp.alt_m - self.alt_m
        if not height <= self.max_height_m + slack_m:
            return f"{height:.1f} m high (fence {self.max_height_m:.0f} m)"
        if not height >= -self.max_height_m - slack_m:
            return f"{-height:.1f} m below take-off (fence {self.max_height_m:.0f} m)"
        return ""


# The last check before a set-point leaves: finite, on the wire's scale, inside the geofence.
#
# The mission clamps every set-point to its geofence (``Geofence.clamp``); ``setpoint_problem``
# is the check after that, where the pilot hands a set-point to the vehicle link or the backend:
# a value that is not finite (a NaN from the platform's frame travels through every comparison),
# too large for the wire's float32, or a position outside the fence gives the reason it must not
# be sent. The pilot then sends nothing, counts it, raises one alarm and puts the helicopter in
# its safe state.

FIELDS: Final = (
    "lat_deg", "lon_deg", "alt_m", "v_north_m_s", "v_east_m_s", "v_down_m_s", "yaw_deg",
)  # fmt: skip
#: The largest float32 (MAVLink's altitude, velocities and yaw are float32 on the wire).
FLOAT32_MAX: Final = 3.4028234663852886e38


def setpoint_problem(sp: SetPoint, fence: Geofence | None) -> str:
    """Why ``sp`` must not be sent ("" when it may); ``fence`` None: no take-off point yet."""
    for name in FIELDS:
        value = getattr(sp, name)
        if not math.isfinite(value):
            return f"{name} is not finite"
        if abs(value) > FLOAT32_MAX:
            return f"{name} is out of range"
    if not (abs(sp.lat_deg) <= 90.0 and abs(sp.lon_deg) <= 180.0):
        return "not a position on the Earth"
    if fence is None:
        return ""
    where = fence.outside(sp)
    return f"outside the geofence: {where}" if where else ""
