"""Safety gates between the platform link and the helicopter.

- ``JumpGate``: a TARGETS frame whose points moved further than the platform could have moved
  since the last accepted frame (max speed * dt + margin) is rejected. A corrupted or spoofed
  frame must not throw the helicopter across the field. The allowance grows with the time since
  the last accepted frame, so a genuine change (a new survey) is accepted once it is plausible.
- ``Geofence``: no set-point leaves a cylinder around the take-off point (a radius and a
  maximum height above the take-off altitude); one that would is clamped to its edge
  (``clamp``, the mission's), and ``outside`` says why one is not inside (the pilot's output
  guard, the last check before a set-point is sent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from bridge.guidance.setpoint import SetPoint
from protocol.geodesy import local_offset, local_point
from protocol.messages import Targets

#: What ``Geofence.outside`` allows past the edge: a clamped set-point sits on it, and the wire
#: rounds a latitude to 1e-7 degrees (1.1 cm).
FENCE_SLACK_M = 0.05


@dataclass(frozen=True, slots=True)
class GateVerdict:
    """Whether a frame passed, and if not, the alarm text."""

    accepted: bool
    alarm: str = ""


class JumpGate:
    """Rejects frames whose points jump further than the platform could move."""

    def __init__(self, max_speed_m_s: float = 5.0, margin_m: float = 0.5) -> None:
        self.max_speed_m_s = max_speed_m_s
        self.margin_m = margin_m
        self._last: tuple[float, Targets] | None = None
        self.rejected = 0

    def check(self, targets: Targets, time_s: float) -> GateVerdict:
        """Accept (and remember) or reject the frame taken at ``time_s``."""
        if self._last is None:
            self._last = (time_s, targets)
            return GateVerdict(True)
        last_t, last = self._last
        allowed = self.max_speed_m_s * max(time_s - last_t, 0.0) + self.margin_m
        jump = max_jump_m(last, targets)
        if jump > allowed:
            self.rejected += 1
            return GateVerdict(
                False,
                f"targets jumped {jump:.1f} m in {time_s - last_t:.2f} s "
                f"(at most {allowed:.1f} m plausible): frame rejected",
            )
        self._last = (time_s, targets)
        return GateVerdict(True)

    def reset(self) -> None:
        self._last = None


def max_jump_m(a: Targets, b: Targets) -> float:
    """The largest horizontal distance any of the eight points moved between two frames."""
    worst = 0.0
    for (lat0, lon0), (lat1, lon1) in zip(a.points, b.points, strict=False):
        dn, de = local_offset(lat0, lon0, lat1, lon1)
        worst = max(worst, math.hypot(dn, de))
    return worst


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
