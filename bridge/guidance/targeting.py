"""Target choice and prediction: the task's point, predicted to when the set-point takes effect.

``Guidance`` holds the last accepted TARGETS frame (after the jump gate), the turn-rate
estimate and the link timing. ``setpoint(point_no, hook_height_m, deck_alt_m, now)`` gives the
helicopter's reference point over bucket point ``point_no`` (1-4 grab, 5-8 place), with the
hook ``hook_height_m`` above the deck: the reference point is ``hook_length_m`` above the hook.
The yaw is the platform's (predicted) heading.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from bridge.guidance.gates import GateVerdict, JumpGate
from bridge.guidance.prediction import (
    TARGETS_WIRE_BYTES,
    LinkTiming,
    Motion,
    TurnRateEstimator,
    displacement_ne,
    predicted_heading_deg,
    velocity_ne,
)
from bridge.guidance.setpoint import SetPoint
from protocol.geodesy import body_to_ned, local_point
from protocol.messages import N_POINTS, Targets


@dataclass(frozen=True, slots=True)
class GuidanceConfig:
    """How guidance predicts and where it puts the reference point."""

    timing: LinkTiming = field(default_factory=LinkTiming)
    compensate: bool = True
    hook_length_m: float = 2.0
    turn_window_s: float = 0.3
    #: How far ahead of the position the velocity feed-forward is taken: an autopilot's
    #: velocity loop lags its command, so a turning point's velocity is sent that much early.
    velocity_lead_s: float = 0.0
    max_platform_speed_m_s: float = 5.0
    jump_margin_m: float = 0.5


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
        self.gate = JumpGate(self.config.max_platform_speed_m_s, self.config.jump_margin_m)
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

    def accept(
        self, targets: Targets, arrival_s: float, n_bytes: int = TARGETS_WIRE_BYTES
    ) -> GateVerdict:
        """Pass a frame through the jump gate; an accepted one becomes the current fix."""
        fix_time = self.config.timing.fix_time_s(arrival_s, n_bytes)
        verdict = self.gate.check(targets, fix_time)
        if verdict.accepted:
            rate = self._turn.update(fix_time, targets.heading_deg)
            motion = Motion(targets.v_north_m_s, targets.v_east_m_s, targets.heading_deg, rate)
            self.fix = Fix(targets, arrival_s, fix_time, motion)
        return verdict

    def age_s(self, now: float) -> float:
        """Time since the current fix arrived (infinite before the first)."""
        return float("inf") if self.fix is None else now - self.fix.arrival_s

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
        fix = self.fix
        lat, lon = fix.targets.points[point_no - 1]
        m = fix.motion
        if not self.config.compensate:
            return PointState(at_s, lat, lon, m.v_north_m_s, m.v_east_m_s, m.heading_deg)
        h = at_s - fix.fix_time_s
        arm = self.arm_ne(point_no, m.heading_deg)
        dn, de = displacement_ne(m, arm, h)
        vn, ve = velocity_ne(m, arm, h + velocity_lead_s)
        plat, plon = local_point(lat, lon, dn, de)
        return PointState(at_s, plat, plon, vn, ve, predicted_heading_deg(m, h))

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
