"""Target choice and prediction: the task's point, predicted to when the set-point takes effect.

``Guidance`` holds the last accepted TARGETS frame (after the jump gate), the turn-rate
estimate and the link timing. When an accepted frame moves the points by more than the
gate's margin (a re-anchor after the gate settled on a new track, or a frame after a long
gap) the predicted points glide there at ``glide_speed_m_s`` instead of jumping.

``setpoint(point_no, hook_height_m, deck_alt_m, now)`` gives the helicopter's reference
point over bucket point ``point_no`` (1-4 grab, 5-8 place), with the hook ``hook_height_m``
above the deck: the reference point is ``hook_length_m`` above the hook. The yaw is the
platform's (predicted) heading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from bridge.guidance.gates import GateConfig, GateVerdict, JumpGate
from bridge.guidance.setpoint import SetPoint
from bridge.guidance.track import (
    TARGETS_WIRE_BYTES,
    LinkTiming,
    Motion,
    TurnRateEstimator,
    displacement_ne,
    predicted_heading_deg,
    velocity_ne,
)
from bridge.rig import HOOK_LENGTH_M
from protocol.geodesy import body_to_ned, local_offset, local_point
from protocol.messages import N_POINTS, LatLon, Targets


@dataclass(frozen=True, slots=True)
class GuidanceConfig:
    """How guidance predicts and where it puts the reference point."""

    timing: LinkTiming = field(default_factory=LinkTiming)
    compensate: bool = True  # predict the points to when the set-point takes effect (latency)
    hook_length_m: float = HOOK_LENGTH_M  # bridge.rig: one default, measured on the rig
    turn_window_s: float = 0.3  # the platform's turn rate: a slope over this much heading
    #: How far ahead of the position the velocity feed-forward is taken: an autopilot's
    #: velocity loop lags its command, so a turning point's velocity is sent that much early.
    velocity_lead_s: float = 0.0
    #: The platform's maximum speed: the jump gate rejects frames claiming more.
    max_platform_speed_m_s: float = 5.0
    #: The jump gate's position tolerance with no time elapsed, and the most an accepted
    #: frame moves the predicted points at once (the rest glides).
    jump_margin_m: float = 0.5
    #: How fast the predicted points glide to a re-anchored track, on top of the platform's
    #: own motion: the platform's cruising speed, well under its maximum, so the helicopter
    #: is never asked to move faster than the platform could have (a 10 m re-anchor: 5 s).
    glide_speed_m_s: float = 2.0
    gate: GateConfig = field(default_factory=GateConfig)

    def __post_init__(self) -> None:
        if not 0.0 < self.glide_speed_m_s <= self.max_platform_speed_m_s:
            raise ValueError(
                f"glide_speed_m_s must be in (0, max_platform_speed_m_s], "
                f"got {self.glide_speed_m_s!r}"
            )


@dataclass(frozen=True, slots=True)
class PointState:
    """A bucket point predicted to a moment: position, velocity and the platform's heading."""

    time_s: float
    lat_deg: float
    lon_deg: float
    v_north_m_s: float
    v_east_m_s: float
    heading_deg: float


@dataclass(frozen=True, slots=True)
class Fix:
    """An accepted TARGETS frame with its fix time and the motion estimated at it."""

    targets: Targets
    arrival_s: float
    fix_time_s: float
    motion: Motion


class Guidance:
    """Pure guidance: frames and ``now`` in, predicted points and set-points out."""

    def __init__(
        self, config: GuidanceConfig | None = None, offsets: Sequence[tuple[float, float]] = ()
    ) -> None:
        self.config = config or GuidanceConfig()
        cfg = self.config
        self.gate = JumpGate(cfg.max_platform_speed_m_s, cfg.jump_margin_m, cfg.gate)
        self._glide = Glide(cfg.glide_speed_m_s, cfg.jump_margin_m)
        self._turn = TurnRateEstimator(self.config.turn_window_s)
        self._offsets: tuple[tuple[float, float], ...] = ()
        self.set_offsets(offsets)
        self.fix: Fix | None = None

    def set_offsets(self, offsets: Sequence[tuple[float, float]]) -> None:
        """The survey's body offsets (forward_m, right_m) of the eight points from the antenna.

        Without them the velocity in TARGETS is taken as each point's own (exact for straight
        motion; when turning the error grows with the distance from the antenna).
        """
        if offsets and len(offsets) != N_POINTS:
            raise ValueError(f"needs {N_POINTS} offsets, got {len(offsets)}")
        self._offsets = tuple(offsets)
        self.gate.set_offsets(self._offsets)

    def set_fix_type(self, fix_type: int | None) -> None:
        """The platform's GPS fix type (STATUS): a poorer fix widens the gate's margin."""
        self.gate.set_fix_type(fix_type)

    def accept(
        self, targets: Targets, arrival_s: float, n_bytes: int = TARGETS_WIRE_BYTES
    ) -> GateVerdict:
        """Pass a frame through the jump gate; an accepted one becomes the current fix."""
        fix_time = self.config.timing.fix_time_s(arrival_s, n_bytes)
        verdict = self.gate.check(targets, fix_time)
        if verdict.accepted:
            rate = self._turn.update(fix_time, targets.heading_deg)
            motion = Motion(targets.v_north_m_s, targets.v_east_m_s, targets.heading_deg, rate)
            new = Fix(targets, arrival_s, fix_time, motion)
            before = self._points_at(fix_time)
            self.fix = new
            if before:
                self._glide.moved(fix_time, before, self._points_at(fix_time))
        return verdict

    def age_s(self, now: float) -> float:
        """How old the targets are: since the current fix arrived (infinite before the first),
        or, while frames keep disagreeing with the track, how long that has gone on."""
        if self.fix is None:
            return float("inf")
        disagreeing = self.gate.disagreement_s(self.config.timing.fix_time_s(now))
        return max(now - self.fix.arrival_s, disagreeing)

    def disagreeing(self, now: float) -> bool:
        """The gate is rejecting frames (an episode is open): no descent."""
        return self.gate.disagreeing(self.config.timing.fix_time_s(now))

    def arm_ne(self, point_no: int, heading_deg: float) -> tuple[float, float]:
        """The point's (north_m, east_m) from the antenna at this heading (0, 0 if unknown)."""
        if not self._offsets:
            return 0.0, 0.0
        forward, right = self._offsets[point_no - 1]
        return body_to_ned(forward, right, heading_deg)

    def predict(self, point_no: int, at_s: float, velocity_lead_s: float = 0.0) -> PointState:
        """Bucket point ``point_no`` (1..8) as it will be at ``at_s``.

        The velocity is the point's at ``at_s + velocity_lead_s``.
        """
        if self.fix is None:
            raise LookupError("no platform targets yet")
        if not 1 <= point_no <= N_POINTS:
            raise ValueError(f"bucket point {point_no} is not in 1..{N_POINTS}")
        lat, lon, vn, ve, hdg = self._raw(point_no, at_s, velocity_lead_s)
        gn, ge = self._glide.offset(point_no, at_s)
        if gn or ge:
            lat, lon = local_point(lat, lon, gn, ge)
        return PointState(at_s, lat, lon, vn, ve, hdg)

    def _points_at(self, at_s: float) -> list[tuple[float, float]]:
        """Every point from the current fix alone at ``at_s`` (empty before the first fix)."""
        if self.fix is None:
            return []
        return [self._raw(k, at_s)[:2] for k in range(1, N_POINTS + 1)]

    def _raw(
        self, point_no: int, at_s: float, velocity_lead_s: float = 0.0
    ) -> tuple[float, float, float, float, float]:
        """The point from the current fix alone: lat, lon, v_north, v_east, heading."""
        assert self.fix is not None
        fix = self.fix
        lat, lon = fix.targets.points[point_no - 1]
        m = fix.motion
        if not self.config.compensate:
            return lat, lon, m.v_north_m_s, m.v_east_m_s, m.heading_deg
        h = at_s - fix.fix_time_s
        arm = self.arm_ne(point_no, m.heading_deg)
        dn, de = displacement_ne(m, arm, h)
        vn, ve = velocity_ne(m, arm, h + velocity_lead_s)
        plat, plon = local_point(lat, lon, dn, de)
        return plat, plon, vn, ve, predicted_heading_deg(m, h)

    def setpoint(
        self,
        point_no: int,
        hook_height_m: float,
        deck_alt_m: float,
        now: float,
        v_down_m_s: float = 0.0,
    ) -> SetPoint:
        """The reference point over ``point_no`` with the hook ``hook_height_m`` above the deck."""
        at = self.config.timing.effect_time_s(now)
        p = self.predict(point_no, at, self.config.velocity_lead_s)
        alt = deck_alt_m + hook_height_m + self.config.hook_length_m
        return SetPoint(
            at, p.lat_deg, p.lon_deg, alt, p.v_north_m_s, p.v_east_m_s, v_down_m_s, p.heading_deg
        )


# The glide: an accepted frame never moves the predicted points by more than a margin at once.
#
# When a new fix puts a point further than ``band_m`` from where the previous fix put it (the
# gate re-anchored on a new track, or a frame came after a long gap) the difference beyond the
# band is kept as an offset on that point, and the offset shrinks at ``speed_m_s``. So the
# set-point moves with the platform's predicted motion plus at most ``speed_m_s``: a re-anchor
# glides instead of throwing the helicopter across the deck. Pure: times are passed in.

Offset = tuple[float, float]


class Glide:
    """Per-point (north_m, east_m) offsets, each shrinking at ``speed_m_s`` from ``time_s``."""

    def __init__(self, speed_m_s: float, band_m: float) -> None:
        self.speed_m_s = speed_m_s
        self.band_m = band_m
        self._time_s = 0.0
        self._offsets: tuple[Offset, ...] = ()

    def offset(self, point_no: int, at_s: float) -> Offset:
        """What to add to point ``point_no``'s prediction at ``at_s``."""
        if not self._offsets:
            return 0.0, 0.0
        n, e = self._offsets[point_no - 1]
        size = math.hypot(n, e)
        if size == 0.0:
            return 0.0, 0.0
        left = size - self.speed_m_s * max(at_s - self._time_s, 0.0)
        if left <= 0.0:
            return 0.0, 0.0
        return n * left / size, e * left / size

    def moved(self, at_s: float, before: Sequence[LatLon], after: Sequence[LatLon]) -> None:
        """A new fix moved the points from ``before`` to ``after`` (both predicted to ``at_s``)."""
        offsets: list[Offset] = []
        for k, ((lat0, lon0), (lat1, lon1)) in enumerate(zip(before, after, strict=True), 1):
            cn, ce = self.offset(k, at_s)
            dn, de = _beyond(*local_offset(lat1, lon1, lat0, lon0), self.band_m)
            offsets.append((cn + dn, ce + de))
        self._time_s = at_s
        self._offsets = tuple(offsets) if any(n or e for n, e in offsets) else ()


def _beyond(n: float, e: float, band_m: float) -> Offset:
    """The part of (n, e) beyond ``band_m`` (zero inside it)."""
    d = math.hypot(n, e)
    if d <= band_m:
        return 0.0, 0.0
    k = 1.0 - band_m / d
    return n * k, e * k
