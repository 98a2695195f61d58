"""The descent gate: may the hook go down to the deck now? It judges the hook's predicted error.

A fixed turn-rate limit (the old 5 deg/s) never served a platform that keeps turning, and let
through a swerve that stayed under it. What a grab or a release needs is the hook within the
place tolerance, so the gate predicts how far the hook will be from its point and refuses a
descent (or stops one) when that is over ``budget_m``. The prediction has three parts:

- **prediction**: how well the platform is predicted at all. The jump gate holds each frame
  against the dead-reckoned track (``track.Track.residual``) and keeps the accepted frames'
  position residuals; their rms over ``window_s``, times ``residual_gain``, is this part. On
  a straight or a steady circle (the constant turn-rate model is exact there) it is the GPS
  noise, millimetres with RTK; in a swerve, or with a poor fix, it grows.
- **turn**: the point's centripetal acceleration ``|w| v`` (``w`` the turn rate, ``v`` the
  point's own speed) times ``lag_s2``. The set-point carries the point's velocity but not its
  acceleration, so the helicopter's position loop lags a point on a curve by about that much
  (a loop of gain ``k`` on position behind a velocity loop lags a ramp of acceleration ``a``
  by roughly ``a / k^2``).
- **swerve**: how much that acceleration has changed over ``window_s`` (its largest minus its
  smallest, signed), times ``swerve_s2``: a helicopter settled on a steady turn is not yet
  settled on a new one. A figure-eight's reversal swaps ``+a`` for ``-a``.

A steady 12 deg/s turn (a 10 m circle at 2 m/s) gives a few centimetres and is served; a swerve
does not pass until the helicopter could have caught up. Beyond ``max_turn_deg_s`` nothing is
served (the prediction's constant turn rate is a poor model past what the car can hold).
Every refusal says why, in one line, with each part's share.

Pure: times and motions are passed in (``observe``), and ``verdict`` reads only what it was
given. ArduPilot's own payload place waits for a steady hover before it opens the gripper
(``PKG_RELEASE_HOLD`` in ``plane_package_place.lua``), and ``MAV_CMD_NAV_PAYLOAD_PLACE``
completes without releasing when it cannot place (MAVLink common.xml); this gate is the
moving-deck form of the same care.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class HookErrorConfig:
    """How the descent gate predicts the hook's error (defaults from the simulated runs).

    - ``budget_m`` (0.10): the most predicted error a descent starts or goes on with: the
      0.25 m place rule less the helicopter's own noise (p95 about 6 cm) and room.
    - ``window_s`` (1.0): how far back residuals and accelerations count (20 frames).
    - ``residual_gain`` (1.0): the track's residual is over one frame (50 ms) and mostly
      the fix's own noise, which the helicopter does not follow; what the hook feels of an
      unpredictable platform is about the residual itself.
    - ``lag_s2`` (0.08): hook error per m/s^2 of the point's acceleration, what is left of
      the lag with the velocity lead (``GuidanceConfig.velocity_lead_s``) set to the
      autopilot's velocity time constant (the simulated helicopter on a steady circle).
    - ``swerve_s2`` (0.25): per m/s^2 of change of the point's acceleration in the window:
      the helicopter's velocity and position loops take about a second to settle on it.
    - ``max_turn_deg_s`` (15): no descent while the platform turns faster (the envelope is
      12 deg/s; the car's hardest is about 27).
    """

    budget_m: float = 0.10
    window_s: float = 1.0
    residual_gain: float = 1.0
    lag_s2: float = 0.08
    swerve_s2: float = 0.25
    max_turn_deg_s: float = 15.0

    def __post_init__(self) -> None:
        for name in self.__slots__:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"hook error config: {name} must be >= 0, got {value!r}")


@dataclass(frozen=True, slots=True)
class HookErrorVerdict:
    """The predicted hook error, its parts, and why a descent is refused ("" when allowed)."""

    error_m: float
    prediction_m: float
    turn_m: float
    swerve_m: float
    turn_rate_deg_s: float
    reason: str = ""

    @property
    def allowed(self) -> bool:
        return not self.reason


class HookErrorGate:
    """Keeps the recent turn rates and point accelerations; judges the hook's predicted error."""

    def __init__(self, config: HookErrorConfig | None = None) -> None:
        self.config = config or HookErrorConfig()
        self._accel: deque[tuple[float, float]] = deque()  # (fix time, signed w * v)
        self._rate_deg_s = 0.0

    def observe(self, time_s: float, turn_rate_deg_s: float, point_speed_m_s: float) -> None:
        """A fix's time, the turn rate estimated at it and the leg's point's speed."""
        if self._accel and time_s <= self._accel[-1][0]:
            return  # the same fix again (asked every tick), or one out of order
        self._rate_deg_s = turn_rate_deg_s
        self._accel.append((time_s, math.radians(turn_rate_deg_s) * point_speed_m_s))
        while self._accel and time_s - self._accel[0][0] > self.config.window_s:
            self._accel.popleft()

    def verdict(self, residuals: Iterable[tuple[float, float]]) -> HookErrorVerdict:
        """Judge now, given the jump gate's (fix time, position residual m) of accepted frames."""
        c = self.config
        if not self._accel:
            return HookErrorVerdict(0.0, 0.0, 0.0, 0.0, 0.0, "no platform motion known yet")
        latest = self._accel[-1][0]
        recent = [r for t, r in residuals if latest - t <= c.window_s]
        rms = math.sqrt(math.fsum(r * r for r in recent) / len(recent)) if recent else 0.0
        accels = [a for _, a in self._accel]
        prediction = c.residual_gain * rms
        turn = c.lag_s2 * abs(accels[-1])
        swerve = c.swerve_s2 * (max(accels) - min(accels))
        error = prediction + turn + swerve
        rate = self._rate_deg_s
        why = ""
        if abs(rate) > c.max_turn_deg_s:
            limit = c.max_turn_deg_s
            why = f"platform turning {rate:+.1f} deg/s (a descent needs {limit:.0f} or less)"
        elif error > c.budget_m:
            why = (
                f"predicted hook error {error:.2f} m over {c.budget_m:.2f} m: "
                f"prediction {prediction:.2f} m (residual rms {rms * 100:.1f} cm), "
                f"turn {turn:.2f} m ({rate:+.1f} deg/s), swerve {swerve:.2f} m"
            )
        return HookErrorVerdict(error, prediction, turn, swerve, rate, why)
