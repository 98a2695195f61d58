"""Checks run every tick: motor interlock, auto-disarm, ground-station loss, geofence, offboard.

ArduPilot (traditional heli): the interlock comes from MAV_CMD_DO_AUX_FUNCTION 32 or RC 8
overridden by the ground station (lapsing 3 s after the last RC_CHANNELS_OVERRIDE); armed on the
ground with the interlock low for DISARM_DELAY it disarms; GCS heartbeat loss for
FS_GCS_TIMEOUT triggers FS_GCS_ENABLE (1 RTL, 5 land). PX4: armed on the ground without a
take-off for COM_DISARM_PRFLT, or landed for COM_DISARM_LAND, it disarms; GCS loss for
COM_DL_LOSS_T triggers NAV_DLL_ACT (1 hold, 2 RTL, 3 land); OFFBOARD is entered only while
set-points are fresh (the last within COM_OF_LOSS_T, as PX4's OffboardChecks judge it; PX4's
docs ask for a stream above 2 Hz, which is what keeps it fresh) and falls back
(COM_OBL_RC_ACT; without RC, PX4 returns for the modes that need it) when they stop for
COM_OF_LOSS_T, saying "Failsafe activated" as PX4 does.
Both: a fence of radius FENCE_RADIUS / GF_MAX_HOR_DIST around home and a ceiling.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from sim_vehicle.heli import modes

if TYPE_CHECKING:
    from sim_vehicle.heli.vehicle import SimVehicle

RC_OVERRIDE_TIMEOUT_S = 3.0


class Failsafes:
    """The vehicle's supervisory rules; ``check`` once per tick."""

    def __init__(self, v: SimVehicle) -> None:
        self.v = v
        ardupilot = v.flavor == "ardupilot"
        self.aux_interlock = ardupilot and v.params["SIM_INTERLOCK_BOOT"] >= 0.5
        #: When ArduPilot's pre-arm checks first ran: the first tick with the interlock low.
        self.checks_from: float | None = None
        self.rc8: tuple[int, float] | None = None
        self.last_sp: float | None = None
        self.gcs_lost = False
        self.fence_breached = False

    # --- interlock -------------------------------------------------------------------------

    def rc8_override(self, pwm: int, now: float) -> None:
        if pwm in (0, 65535, 65534):  # "no change" / "release" values
            return
        self.rc8 = (pwm, now)

    def interlock(self, now: float) -> bool:
        if self.rc8 is not None and now - self.rc8[1] <= RC_OVERRIDE_TIMEOUT_S:
            return self.rc8[0] >= 1800
        return self.aux_interlock

    # --- offboard ------------------------------------------------------------------------------

    def setpoint_received(self, now: float) -> None:
        self.last_sp = now

    def offboard_alive(self, now: float) -> bool:
        """A set-point arrived within COM_OF_LOSS_T (PX4's test for the offboard signal)."""
        if self.last_sp is None:
            return False
        return now - self.last_sp <= self.v.params["COM_OF_LOSS_T"]

    def mode_refusal(self, behaviour: str, now: float) -> str | None:
        v = self.v
        if behaviour == modes.OFFBOARD and not self.offboard_alive(now):
            return "Switching to Offboard is currently not available"  # PX4's words
        needs_gps = behaviour not in (modes.STABILIZE, modes.LAND)
        if needs_gps and not v.gps_ready(now):
            return "Flight mode change failed: position estimate not ready"
        return None

    # --- periodic ------------------------------------------------------------------------------

    def check(self, now: float) -> None:
        v = self.v
        v.flight.interlock = self.interlock(now)
        if self.checks_from is None and not v.flight.interlock:
            self.checks_from = now
        if not v.flight.armed:
            self.gcs_lost = self.fence_breached = False
            v.failsafe = ""
            return
        self._auto_disarm(now)
        self._gcs(now)
        self._fence()
        self._offboard(now)

    def _auto_disarm(self, now: float) -> None:
        v, f = self.v, self.v.flight
        since = f.landed_since
        if since is None:
            return
        landed_for = now - max(since, f.armed_at)
        if v.flavor == "ardupilot":
            if f.behaviour in (modes.LAND, modes.RTL) and landed_for >= 1.0 and since > f.armed_at:
                f.disarm("landed")
            elif not f.interlock and landed_for >= v.params["DISARM_DELAY"]:
                f.disarm("interlock not engaged")
            return
        ever_flew = since > f.armed_at
        limit = v.params["COM_DISARM_LAND"] if ever_flew else v.params["COM_DISARM_PRFLT"]
        if f.takeoff_up_m is None and limit > 0 and landed_for >= limit:
            f.disarm("landed" if ever_flew else "no take-off")

    def _act(self, reason: str, behaviour: str) -> None:
        v = self.v
        v.failsafe = reason
        v.say(f"Failsafe: {reason}" if v.flavor == "ardupilot" else "Failsafe activated", 2)
        if v.flight.landed:
            v.flight.disarm(reason)
            return
        v.set_mode(v.modes.name_for(behaviour), now=None, failsafe=True)

    def _gcs(self, now: float) -> None:
        v = self.v
        last = v.last_gcs_heartbeat
        if last is None:
            return
        p = v.params
        if v.flavor == "ardupilot":
            timeout, action = p["FS_GCS_TIMEOUT"], {1: modes.RTL, 5: modes.LAND}
            chosen = action.get(int(p["FS_GCS_ENABLE"]), modes.RTL if p["FS_GCS_ENABLE"] else "")
        else:
            timeout, action = p["COM_DL_LOSS_T"], {1: modes.HOLD, 2: modes.RTL, 3: modes.LAND}
            chosen = action.get(int(p["NAV_DLL_ACT"]), "")
        lost = now - last > timeout
        if lost and not self.gcs_lost and chosen:
            self.gcs_lost = True
            if v.flight.behaviour not in (modes.RTL, modes.LAND):
                self._act("ground station lost", chosen)
        elif not lost:
            self.gcs_lost = False

    def fence_enabled(self) -> bool:
        """Whether the geofence is switched on by its parameters."""
        p = self.v.params
        return p["FENCE_ENABLE"] >= 1 if self.v.flavor == "ardupilot" else p["GF_ACTION"] >= 2

    def _fence(self) -> None:
        v, d, p = self.v, self.v.flight.dyn, self.v.params
        on = self.fence_enabled()
        if v.flavor == "ardupilot":
            radius, ceiling = p["FENCE_RADIUS"], p["FENCE_ALT_MAX"]
            action = modes.LAND if p["FENCE_ACTION"] == 2 else modes.RTL
        else:
            radius, ceiling = p["GF_MAX_HOR_DIST"], p["GF_MAX_VER_DIST"]
            action = {2: modes.HOLD, 3: modes.RTL}.get(int(p["GF_ACTION"]), modes.LAND)
        out = (radius > 0 and math.hypot(d.n, d.e) > radius) or (0 < ceiling < d.u)
        if on and out and not self.fence_breached:
            self.fence_breached = True
            if v.flight.behaviour not in (modes.RTL, modes.LAND):
                self._act("geofence breached", action)
        elif not out:
            self.fence_breached = False

    def _offboard(self, now: float) -> None:
        v = self.v
        if v.flavor != "px4" or v.flight.behaviour != modes.OFFBOARD:
            return
        last = self.last_sp
        if last is not None and now - last <= v.params["COM_OF_LOSS_T"]:
            return
        # COM_OBL_RC_ACT: 0 position, 1 altitude, 2 manual (each needs RC, which this vehicle
        # has not: PX4 SITL then returns), 3 return, 4 land, 5 hold, 6 terminate, 7 disarm
        act = {4: modes.LAND, 5: modes.HOLD, 6: modes.LAND, 7: modes.LAND}.get(
            int(v.params["COM_OBL_RC_ACT"]), modes.RTL
        )
        self._act("offboard set-points lost", act)
