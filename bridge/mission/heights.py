"""Heights and set-points: where each phase wants the helicopter, and the hook's ramp.

The hook height above the deck is ramped towards the phase's goal at the configured vertical
speeds, and the ramp rate goes out as the vertical feed-forward. Over the platform the
set-point is guidance's prediction of the task's point; when targets are stale, in a hold and
on the way home it is an anchor (a fixed position) or the take-off point.
"""

from __future__ import annotations

from bridge.guidance.setpoint import SetPoint
from bridge.guidance.targeting import Guidance
from bridge.mission import state as st
from bridge.mission.config import MissionConfig
from bridge.mission.phases import LEG_PHASES, Phase
from bridge.mission.sequence import Sequencer


class Heights(Sequencer):
    """The hook's ramp, the anchors, and the set-point each phase wants."""

    def __init__(self, cfg: MissionConfig, guidance: Guidance) -> None:
        super().__init__(cfg, guidance)
        self.hook_cmd_m = 0.0
        self.v_down_m_s = 0.0
        self._ramp_at: float | None = None
        self._anchor: tuple[float, float] | None = None
        self._climb_first = False
        self._climb_point: int | None = None

    def deck(self) -> float:
        deck = st.deck_alt_m(self.cfg, self.world)
        return deck if deck is not None else (self.home.alt_m if self.home else 0.0)

    def alt_for(self, hook_height_m: float) -> float:
        """The reference point's altitude (AMSL) with the hook this high above the deck."""
        return self.deck() + hook_height_m + self.cfg.guidance.hook_length_m

    def hook_goal(self) -> float:
        leg = self.leg
        if self.phase in (Phase.DESCEND, Phase.GRAB, Phase.RELEASE) and leg is not None:
            return self.cfg.grab_height_m if leg.action == "grab" else self.cfg.release_height_m
        return self.cfg.transit_height_m

    def _ramp(self, now: float) -> None:
        dt = 0.0 if self._ramp_at is None else max(now - self._ramp_at, 0.0)
        self._ramp_at = now
        goal = self.hook_goal()
        diff = goal - self.hook_cmd_m
        if diff < 0:
            step = min(-diff, self.cfg.descend_speed_m_s * dt)
            self.hook_cmd_m -= step
            self.v_down_m_s = self.cfg.descend_speed_m_s if step < -diff else 0.0
        else:
            step = min(diff, self.cfg.climb_speed_m_s * dt)
            self.hook_cmd_m += step
            self.v_down_m_s = -self.cfg.climb_speed_m_s if step < diff else 0.0

    def at_height(self) -> bool:
        """The ramp has reached its goal and the helicopter is there too."""
        pos = self.world.position
        goal = self.hook_goal()
        if pos is None or abs(self.hook_cmd_m - goal) > 1e-6:
            return False
        return abs(pos.alt_m - self.alt_for(goal)) <= self.cfg.alt_tolerance_m

    def freeze_anchor(self) -> None:
        pos = self.world.position
        if pos is not None:
            self._anchor = (pos.lat_deg, pos.lon_deg)

    def track_point(self) -> int | None:
        """The bucket point the helicopter follows: the task's, or in a climb the one left."""
        if self.phase is Phase.CLIMB and self._climb_point is not None:
            return self._climb_point
        leg = self.leg
        return leg.point if leg is not None else None

    def _return_alt(self) -> float:
        return self.alt_for(self.cfg.transit_height_m)

    def _anchored(self, alt_m: float, yaw_deg: float = 0.0) -> SetPoint | None:
        if self._anchor is None:
            return None
        return SetPoint(self.now, self._anchor[0], self._anchor[1], alt_m, yaw_deg=yaw_deg)

    def desired_setpoint(self, now: float) -> SetPoint | None:
        """The set-point the current phase wants now (None: send nothing)."""
        phase, point = self.phase, self.track_point()
        if phase in (Phase.OFFBOARD_PREP, Phase.OFFBOARD) and self.home is not None:
            return self._anchored(self.home.alt_m + self.takeoff_rel_alt_m())
        if not self.airborne:
            return None
        if phase in LEG_PHASES and point is not None:
            fresh = self.guidance.age_s(now) <= self.cfg.target_stale_s
            if fresh and self.guidance.fix is not None:
                return self.guidance.setpoint(
                    point, self.hook_cmd_m, self.deck(), now, self.v_down_m_s
                )
            return self._anchored(self._return_alt())
        if phase is Phase.HOLD or phase in LEG_PHASES:
            return self._anchored(max(self._return_alt(), self.alt_for(self.hook_cmd_m)))
        if phase is Phase.RETURNING and self.home is not None and not self.autopilot_return:
            if self._climb_first:
                return self._anchored(self._return_alt())
            home = self.home
            return SetPoint(now, home.lat_deg, home.lon_deg, self._return_alt())
        return None
