"""From the ground to the first leg: preflight checks, arming, run-up, take-off, mode switch.

ArduPilot traditional helicopter: request streams (it sends none by default), wait for GPS and
EKF readiness, switch to GUIDED, arm with the motor interlock low, raise the interlock
(MAV_CMD_DO_AUX_FUNCTION function 32), wait for the rotor run-up, take off.
PX4: arm, take off, stream set-points for a while (the offboard proof of life), then OFFBOARD.
With ``control="follow"`` both flavours, once at take-off height, stream the target for a
while and then switch to the autopilot's follow mode (ArduPilot FOLLOW, PX4
AUTO.FOLLOW_TARGET) instead; ArduPilot still takes off in GUIDED.
"""

from __future__ import annotations

from bridge.guidance.targeting import Guidance
from bridge.mission import state as st
from bridge.mission.commands import (
    Arm,
    Disarm,
    MotorInterlock,
    RequestStreams,
    ReturnHome,
    SetMode,
    Takeoff,
)
from bridge.mission.config import MissionConfig
from bridge.mission.core import Core
from bridge.mission.events import CommandAck
from bridge.mission.phases import Phase

GUIDED_MODE = {"ardupilot": "GUIDED", "px4": "OFFBOARD"}
FOLLOW_MODE = {"ardupilot": "FOLLOW", "px4": "AUTO.FOLLOW_TARGET"}


class Sequencer(Core):
    """The ground and take-off phases."""

    def __init__(self, cfg: MissionConfig, guidance: Guidance) -> None:
        super().__init__(cfg, guidance)
        self.runup_done = False
        self.autopilot_return = False  # RETURNING flown by the autopilot's RTL, not set-points
        self._preflight_seen: tuple[str, ...] = ()
        self._streams_at: float | None = None

    @property
    def ardupilot(self) -> bool:
        return self.cfg.flavor == "ardupilot"

    @property
    def follow(self) -> bool:
        return self.cfg.control == "follow"

    def in_guided_mode(self) -> bool:
        return self.world.mode.strip().upper() == GUIDED_MODE[self.cfg.flavor]

    def in_flight_mode(self) -> bool:
        """In the mode the legs are flown in: GUIDED/OFFBOARD, or the follow mode."""
        if not self.follow:
            return self.in_guided_mode()
        return self.world.mode.strip().upper() == FOLLOW_MODE[self.cfg.flavor]

    def takeoff_rel_alt_m(self) -> float:
        """Take off straight to the transit altitude (at least 2 m up)."""
        deck = st.deck_alt_m(self.cfg, self.world)
        if deck is None or self.home is None:
            return self.cfg.transit_height_m + self.cfg.guidance.hook_length_m
        target = deck + self.cfg.transit_height_m + self.cfg.guidance.hook_length_m
        return max(target - self.home.alt_m, 2.0)

    def advance_ground(self) -> None:
        handler = {
            Phase.PREFLIGHT: self._preflight,
            Phase.SET_GUIDED: self._set_guided,
            Phase.ARMING: self._arming,
            Phase.INTERLOCK: self._interlock,
            Phase.RUNUP: self._runup,
            Phase.TAKEOFF: self._takeoff,
            Phase.CLIMB_OUT: self._climb_out,
            Phase.OFFBOARD_PREP: self._offboard_prep,
            Phase.OFFBOARD: self._offboard,
        }.get(self.phase)
        if handler is not None:
            handler()

    def _preflight(self) -> None:
        if self.world.position is None and (
            self._streams_at is None or self.now - self._streams_at >= 5.0
        ):
            self._streams_at = self.now
            self.out.append(RequestStreams())
        problems = tuple(st.preflight_problems(self.cfg, self.world, self.guidance, self.now))
        if problems != self._preflight_seen:
            self._preflight_seen = problems
            if problems:
                self.note("preflight waiting", "; ".join(problems))
        if not problems:
            self.home = self.world.position
            self.note("preflight passed")
            self.go(Phase.SET_GUIDED if self.ardupilot else Phase.ARMING)

    def _set_guided(self) -> None:
        if self.in_guided_mode():
            self.go(Phase.ARMING, f"mode {self.world.mode}")
        elif not self.retry(SetMode("guided")):
            self.fail("GUIDED mode refused")

    def _arming(self) -> None:
        if self.world.armed:
            self.go(Phase.INTERLOCK if self.ardupilot else Phase.TAKEOFF, "armed")
            return
        cmds = (MotorInterlock(False), Arm()) if self.ardupilot else (Arm(),)
        if not self.retry(*cmds):
            self.fail("arming refused")

    def _interlock(self) -> None:
        if self._disarmed_early():
            return
        if not self.retry(MotorInterlock(True)):
            self.fail("motor interlock refused")

    def _runup(self) -> None:
        if self._disarmed_early():
            return
        if self.runup_done or self.since() >= self.cfg.runup_s:
            why = "rotor run-up complete" if self.runup_done else "run-up time elapsed"
            self.go(Phase.TAKEOFF, why)

    def _takeoff(self) -> None:
        if self._disarmed_early():
            return
        rel = self.takeoff_rel_alt_m()
        amsl = rel + (self.home.alt_m if self.home else 0.0)
        if not self.retry(Takeoff(rel, amsl)):
            self.disarm_and_stop("take-off refused")

    def _climb_out(self) -> None:
        pos, home = self.world.position, self.home
        if pos is None or home is None:
            return
        if pos.alt_m >= home.alt_m + self.takeoff_rel_alt_m() - 0.5:
            direct = self.ardupilot and not self.follow  # already in GUIDED
            self.go(Phase.TRANSIT if direct else Phase.OFFBOARD_PREP, "take-off height")

    def _offboard_prep(self) -> None:
        if self.since() >= self.cfg.offboard_prestream_s:
            self.go(Phase.OFFBOARD, "set-points streaming")

    def _offboard(self) -> None:
        if self.in_flight_mode():
            self.go(Phase.TRANSIT, f"mode {self.world.mode}")
        elif not self.retry(SetMode("follow" if self.follow else "guided")):
            name = FOLLOW_MODE[self.cfg.flavor] if self.follow else "OFFBOARD"
            self.alarm(f"{name} refused", "the autopilot's own return to launch")
            self.autopilot_return = True
            self.out.append(ReturnHome())
            self.go(Phase.RETURNING, f"{name} refused")

    def _disarmed_early(self) -> bool:
        if self.world.armed:
            return False
        self.note("vehicle disarmed", f"in {self.phase.value}: arming again")
        self.go(Phase.ARMING)
        return True

    def ground_ack(self, ack: CommandAck) -> None:
        """Acknowledgements that move the ground phases on."""
        if not ack.accepted:
            self.note(f"{ack.command} refused", ack.detail)
            return
        if self.phase is Phase.INTERLOCK and ack.command == "interlock":
            self.runup_done = False
            self.go(Phase.RUNUP, "interlock raised")
        elif self.phase is Phase.TAKEOFF and ack.command == "takeoff":
            self.airborne = True
            self.go(Phase.CLIMB_OUT, "take-off accepted")

    def fail(self, why: str) -> None:
        self.alarm("mission failed", why)
        self.disarm_and_stop(why, Phase.FAILED)

    def disarm_and_stop(self, why: str, final: Phase = Phase.ABORTED) -> None:
        """On the ground: lower the interlock, disarm, and end the mission."""
        if self.world.armed or self.phase in (Phase.INTERLOCK, Phase.RUNUP, Phase.TAKEOFF):
            if self.ardupilot:
                self.out.append(MotorInterlock(False))
            self.out.append(Disarm())
        self.report.finished_s = self.now
        self.go(final, why)

    def start_return(self, why: str) -> None:
        """Fly home at transit height, then land (climbing first if low)."""
        self.go(Phase.RETURNING, why)
