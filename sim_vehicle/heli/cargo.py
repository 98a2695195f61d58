"""The hook and the buckets: DO_GRIPPER grab and release judged against the platform's deck.

The hook hangs ``SIM_HOOK_M`` straight below the helicopter's reference point (the bottom of
its skids), without swinging. A bucket's handle stands ``SIM_HANDLE_M`` above the deck. A grab
succeeds only when the hook is within 0.25 m horizontally of a grab point that still holds its
bucket, within ``SIM_HANDLE_TOL_M`` of the handle's height, and moving with the deck (relative
horizontal speed under 0.3 m/s). A release within 0.25 m horizontally of a free place point
delivers the bucket there; anywhere else it is dropped. Every outcome is kept for the tests and
the demo's report, and returned as the STATUSTEXT that reports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from protocol.geodesy import flat_earth_offset
from sim_vehicle.deck import Deck

GRAB_RADIUS_M = 0.25
PLACE_RADIUS_M = 0.25
MAX_REL_SPEED_M_S = 0.3


@dataclass(frozen=True, slots=True)
class Hook:
    """The hook's true state in the local frame (north/east/up from home, up above home)."""

    north_m: float
    east_m: float
    up_m: float
    v_north_m_s: float
    v_east_m_s: float


@dataclass(slots=True)
class CargoLog:
    """What happened to the buckets: per bucket 1-4 its state, and the counts."""

    state: dict[int, str] = field(default_factory=lambda: dict.fromkeys(range(1, 5), "waiting"))
    delivered_to: dict[int, int] = field(default_factory=dict)
    grab_attempts: int = 0
    releases: int = 0
    events: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, object]:
        def having(s: str) -> list[int]:
            return [b for b, st in self.state.items() if st == s]

        return {
            "waiting": having("waiting"),
            "carried": having("carried"),
            "delivered": having("delivered"),
            "dropped": having("dropped"),
            "delivered_to": dict(self.delivered_to),
            "grab_attempts": self.grab_attempts,
            "releases": self.releases,
        }


class Cargo:
    """Judges grabs and releases; ``carried`` is the bucket on the hook, if any."""

    def __init__(
        self, deck: Deck, home: tuple[float, float, float],
        handle_m: float = 0.3, handle_tol_m: float = 0.2,
    ) -> None:  # fmt: skip
        self.deck, self.home = deck, home
        self.handle_m, self.handle_tol_m = handle_m, handle_tol_m
        self.log = CargoLog()
        self.carried: int | None = None

    def _points(self) -> list[tuple[float, float]]:
        lat0, lon0, _ = self.home
        return [flat_earth_offset(lat0, lon0, la, lo) for la, lo in self.deck.point_positions()]

    def _say(self, text: str) -> str:
        self.log.events.append(text)
        return text

    def grab(self, hook: Hook) -> tuple[bool, str]:
        """Try to pick up a bucket; (success, the STATUSTEXT reporting it)."""
        self.log.grab_attempts += 1
        if self.carried is not None:
            return False, self._say(f"Gripper: grab refused, bucket {self.carried} on the hook")
        pts = self._points()
        waiting = [b for b in range(1, 5) if self.log.state[b] == "waiting"]
        if not waiting:
            return False, self._say("Gripper: grab failed, no bucket waiting")
        dist = {b: math.hypot(hook.north_m - pts[b - 1][0], hook.east_m - pts[b - 1][1])
                for b in waiting}  # fmt: skip
        b = min(dist, key=lambda k: dist[k])
        if dist[b] > GRAB_RADIUS_M:
            return False, self._say(f"Gripper: grab failed, {dist[b]:.2f} m from bucket {b}")
        handle_up = self.deck.deck_alt_m + self.handle_m - self.home[2]
        dz = hook.up_m - handle_up
        if abs(dz) > self.handle_tol_m:
            return False, self._say(f"Gripper: grab failed, hook {dz:+.2f} m from the handle")
        vn, ve = self.deck.point_velocities()[b - 1]
        rel = math.hypot(hook.v_north_m_s - vn, hook.v_east_m_s - ve)
        if rel >= MAX_REL_SPEED_M_S:
            return False, self._say(f"Gripper: grab failed, {rel:.2f} m/s against the deck")
        self.carried = b
        self.log.state[b] = "carried"
        return True, self._say(f"Gripper: grabbed bucket {b}")

    def release(self, hook: Hook) -> tuple[bool, str]:
        """Open the hook; (delivered, the STATUSTEXT reporting it)."""
        self.log.releases += 1
        b = self.carried
        if b is None:
            return False, self._say("Gripper: released, nothing on the hook")
        self.carried = None
        pts = self._points()
        taken = set(self.log.delivered_to.values())
        free = [p for p in range(5, 9) if p not in taken]
        dist = {p: math.hypot(hook.north_m - pts[p - 1][0], hook.east_m - pts[p - 1][1])
                for p in free}  # fmt: skip
        best = min(dist, key=lambda k: dist[k]) if dist else None
        if best is not None and dist[best] <= PLACE_RADIUS_M:
            self.log.state[b] = "delivered"
            self.log.delivered_to[b] = best
            return True, self._say(f"Gripper: bucket {b} delivered to point {best}")
        self.log.state[b] = "dropped"
        where = f", {dist[best]:.2f} m from point {best}" if best is not None else ""
        return False, self._say(f"Gripper: bucket {b} dropped{where}")
