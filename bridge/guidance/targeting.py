"""Target choice and prediction: the task's point, predicted to when the set-point takes effect.

``Guidance`` holds the last accepted TARGETS frame (after the jump gate), the turn-rate
estimate and the link timing: each frame's fix time from the platform's own timeline
(``PlatformTimeline``: sequence numbers at 20 Hz, ``JitterCorrection`` for the offset to the
station's clock) and the latency estimated online from STATUS (``on_status``, ``gps_clock``;
``bridge.guidance.latency``). When an accepted frame moves the points by more than the
gate's margin (a re-anchor after the gate settled on a new track, or a frame after a long
gap) the predicted points glide there at ``glide_speed_m_s`` instead of jumping
(``track.Glide``).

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
from bridge.guidance.latency import ESTIMATE_WITHIN_S, LatencyEstimator
from bridge.guidance.setpoint import SetPoint
from bridge.guidance.track import (
    STATUS_WIRE_BYTES,
    TARGETS_WIRE_BYTES,
    Glide,
    LinkTiming,
    Motion,
    TurnRateEstimator,
    displacement_ne,
    predicted_heading_deg,
    transmission_time_s,
    velocity_ne,
)
from bridge.rig import HOOK_LENGTH_M
from protocol.geodesy import body_to_ned, local_point
from protocol.messages import N_POINTS, Status, Targets

#: A STATUS that arrives this soon after the line could have carried it queued behind a TARGETS.
QUEUED_SLACK_S = 0.002


@dataclass(frozen=True, slots=True)
class GuidanceConfig:
    """How guidance predicts and where it puts the reference point."""

    timing: LinkTiming = field(default_factory=LinkTiming)
    compensate: bool = True
    hook_length_m: float = HOOK_LENGTH_M  # bridge.rig: one default, measured on the rig
    turn_window_s: float = 0.3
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
        self.timeline = PlatformTimeline()
        self.latency = LatencyEstimator()
        #: The latency the fix times are taken with: the configured one until the estimate.
        self.latency_s = cfg.timing.fix_latency_s
        self.latency_estimated = False
        self._first_status_s: float | None = None
        self._told_estimate = self._warned = False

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
        """Pass a frame through the jump gate; an accepted one becomes the current fix.

        Its fix time is its jitter-corrected arrival less the link's transmission time and
        latency; the turn rate is taken on the platform's own timeline (``PlatformTimeline``).
        """
        remote_s, arrived_s = self.timeline.stamp(targets.seq, arrival_s)
        fix_time = self._fix_time(arrived_s, n_bytes)
        verdict = self.gate.check(targets, fix_time)
        if verdict.accepted:
            rate = self._turn.update(remote_s, targets.heading_deg)
            motion = Motion(targets.v_north_m_s, targets.v_east_m_s, targets.heading_deg, rate)
            new = Fix(targets, arrival_s, fix_time, motion)
            before = self._points_at(fix_time)
            self.fix = new
            if before:
                self._glide.moved(fix_time, before, self._points_at(fix_time))
        return verdict

    def _fix_time(self, arrival_s: float, n_bytes: int = TARGETS_WIRE_BYTES) -> float:
        return self.config.timing.fix_time_s(arrival_s, n_bytes, self.latency_s)

    def on_status(self, status: Status, arrival_s: float) -> None:
        """A STATUS: its seq is the timeline's, its fix time a latency sample."""
        self.timeline.other(status.seq)
        if self._first_status_s is None:
            self._first_status_s = arrival_s
        baud = self.config.timing.platform_baud
        line_s = transmission_time_s(STATUS_WIRE_BYTES, baud)
        if arrival_s - self.timeline.last_arrival_s <= line_s + QUEUED_SLACK_S:
            line_s += transmission_time_s(TARGETS_WIRE_BYTES, baud)  # it waited behind one
        self.latency.status(status.gps_tow_ms, status.fix_type, arrival_s, line_s)
        estimate = self.latency.estimate_s
        if estimate is not None and self.config.timing.estimate_latency:
            self.latency_s, self.latency_estimated = estimate, True

    def gps_clock(self, gps_s: float, station_s: float) -> None:
        """GPS time ``gps_s`` read at station time ``station_s`` (``LatencyEstimator.clock``)."""
        self.latency.clock(gps_s, station_s)

    def latency_note(self, now: float, started_s: float | None = None) -> tuple[str, str] | None:
        """Once each: the estimate made, or (as a warning) not made in ``ESTIMATE_WITHIN_S`` of
        the first STATUS and of ``started_s`` (the mission's start), with why and the
        configured value flown with instead."""
        timing = self.config.timing
        if not timing.estimate_latency or self._first_status_s is None:
            return None
        if self.latency_estimated and not self._told_estimate:
            self._told_estimate = True
            return "latency estimated", (
                f"{self.latency_s:.3f} s from fix to arrival "
                f"(configured {timing.fix_latency_s:.3f} s)"
            )
        late = now - max(self._first_status_s, started_s or 0.0) >= ESTIMATE_WITHIN_S
        if self.latency_estimated or self._warned or not late:
            return None
        self._warned = True
        why = self.latency.why_not
        return "latency not estimated", f"{why}: flying with the configured {self.latency_s:.3f} s"

    def age_s(self, now: float) -> float:
        """How old the targets are: since the current fix arrived (infinite before the first),
        or, while frames keep disagreeing with the track, how long that has gone on."""
        if self.fix is None:
            return float("inf")
        disagreeing = self.gate.disagreement_s(self._fix_time(now))
        return max(now - self.fix.arrival_s, disagreeing)

    def disagreeing(self, now: float) -> bool:
        """The gate is rejecting frames (an episode is open): no descent."""
        return self.gate.disagreeing(self._fix_time(now))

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


# Timing from the platform's own timeline (docs/guidance.md, "Timing").
#
# TARGETS is one frame per GPS fix at 20 Hz, so the frames' sequence numbers count fixes. The
# turn rate is estimated on that count alone (50 ms a fix), and the arrival stamps only give the
# offset between that timeline and the station's clock, through ArduPilot's jitter correction.
# A burst of frames that arrive together is still a row of fixes 50 ms apart, not a turn.

#: The platform's fix period: one TARGETS per fix at 20 Hz (SPEC-platform-link.md).
FIX_PERIOD_S = 0.05


class JitterCorrection:
    """A remote timeline on the station's clock, without the transport's jitter.

    ArduPilot's ``libraries/AP_RTC/JitterCorrection.cpp`` (AP_Follow times FOLLOW_TARGET with
    it), in whole microseconds as there (so a steady stream keeps its exact times). The offset
    between the timelines is the least transport delay seen (no message comes from the
    future); every ``convergence`` samples it is set to the least of those samples, so it
    follows a delay that has grown; a message that would be more than ``max_lag_s`` old moves
    the offset so that it is exactly that old.
    """

    def __init__(self, max_lag_s: float = 0.5, convergence: int = 100) -> None:
        self.max_lag_us = round(max_lag_s * 1e6)
        self.convergence = convergence
        self.offset_us: int | None = None
        self._least_us = 0
        self._count = 0

    @property
    def offset_s(self) -> float | None:
        return None if self.offset_us is None else self.offset_us / 1e6

    def correct(self, remote_s: float, local_s: float) -> float:
        """When a message stamped ``remote_s`` that arrived at ``local_s`` would have arrived
        with the least delay, on the local clock."""
        remote, local = round(remote_s * 1e6), round(local_s * 1e6)
        diff = local - remote
        if self.offset_us is None or diff < self.offset_us:
            self.offset_us = diff
        estimate = remote + self.offset_us
        if estimate + self.max_lag_us < local:
            estimate = local - self.max_lag_us
            self.offset_us = estimate - remote
        self._least_us = min(self._least_us, diff) if self._count else diff
        self._count += 1
        if self._count >= self.convergence:
            self.offset_us, self._count = self._least_us, 0
        return estimate / 1e6


class PlatformTimeline:
    """Each TARGETS frame's place on the platform's timeline, and its jitter-free arrival.

    The 8-bit seq counts every message the platform sends on the link, so the fixes between two
    TARGETS are their seq difference (unwrapped) less the other messages heard in between
    (``other``: STATUS, ACK); a message lost to the radio counts as a fix. A seq that does not
    fit the arrivals (no fix since the last frame, or more than the time since it allows: a
    frame replayed or forged, a platform restarted) counts the fixes by arrival instead, and a
    silence longer than ``reset_gap_s`` starts the jitter correction afresh.
    """

    def __init__(
        self, period_s: float = FIX_PERIOD_S, max_lag_s: float = 0.5, reset_gap_s: float = 1.0
    ) -> None:
        self.period_s = period_s
        self.max_lag_s = max_lag_s
        self.reset_gap_s = reset_gap_s
        self.jitter = JitterCorrection(max_lag_s)
        self.last_arrival_s = -math.inf
        self._seq: int | None = None
        self._others: list[int] = []
        self._fixes = 0

    def other(self, seq: int) -> None:
        """A message of another type with this seq was heard on the link."""
        self._others.append(seq)

    def stamp(self, seq: int, arrival_s: float) -> tuple[float, float]:
        """A TARGETS frame: (its fix's time on the platform's timeline, its arrival corrected
        for jitter on the station's clock)."""
        gap = arrival_s - self.last_arrival_s
        if gap > self.reset_gap_s:
            self.jitter = JitterCorrection(self.max_lag_s)
        self._fixes += self._fixes_since(seq, gap)
        self._seq, self._others, self.last_arrival_s = seq, [], arrival_s
        remote = self._fixes * self.period_s
        return remote, self.jitter.correct(remote, arrival_s)

    def _fixes_since(self, seq: int, gap_s: float) -> int:
        last = self._seq
        if last is None:
            return 0
        by_arrival = max(1, round(gap_s / self.period_s))
        span = (seq - last) & 0xFF
        n = span - sum(1 for o in self._others if 0 < (o - last) & 0xFF < span)
        plausible = n >= 1 and (n - 1) * self.period_s <= gap_s + self.max_lag_s
        return n if plausible and gap_s <= self.reset_gap_s else by_arrival
