"""The demo's ground truth: how far the hook really is from the point it is meant to be over.

``TruthTracker`` samples, at 20 Hz of loop time, the horizontal distance between the simulated
helicopter's hook and the simulator's true bucket point of the mission's current leg, while
the mission is aligned (in its align phase, within the align tolerances of the predicted point
and at height, as the mission itself judges it), descending, grabbing or releasing; ``all_phases``
keeps every sample of those phases (the align phase's approach included) per phase, so a
report can show both; ``low_figures`` is over the low phases only (descend, grab, release:
the hook near the deck, every sample). ``tracking_figures`` turns samples into rms, p95 and
max. The hook's frame is the simulator's local frame (north/east of home); the point is
brought into it the same way the cargo model does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from bridge.clock import every
from bridge.mission import Phase
from bridge.mission.state import alignment
from bridge.pilot.pilot import Pilot
from protocol.geodesy import flat_earth_offset
from sim_vehicle.heli.vehicle import SimVehicle
from sim_vehicle.platform.world import PlatformSim

TRACKED_PHASES = frozenset({Phase.ALIGN, Phase.DESCEND, Phase.GRAB, Phase.RELEASE})
#: The phases with the hook near the deck: every sample of them counts, aligned or not.
LOW_PHASES = (Phase.DESCEND.value, Phase.GRAB.value, Phase.RELEASE.value)
SAMPLE_HZ = 20.0


def tracking_figures(errors_m: Sequence[float]) -> dict[str, float | None]:
    """{rms, p95, max} in metres, rounded to the millimetre (None without samples)."""
    if not errors_m:
        return {"rms": None, "p95": None, "max": None}
    ordered = sorted(errors_m)
    rms = math.sqrt(math.fsum(e * e for e in ordered) / len(ordered))
    p95 = ordered[min(len(ordered) - 1, math.ceil(0.95 * len(ordered)) - 1)]
    return {"rms": round(rms, 4), "p95": round(p95, 4), "max": round(ordered[-1], 4)}


class TruthTracker:
    """Samples the true hook-to-point distance of the leg being flown."""

    def __init__(self, pilot: Pilot, platform: PlatformSim, vehicle: SimVehicle) -> None:
        self.pilot = pilot
        self.platform = platform
        self.vehicle = vehicle
        self.errors_m: list[float] = []
        self.by_phase: dict[str, list[float]] = {}

    def error_m(self) -> float | None:
        """The hook's true horizontal distance from the current leg's point (None off a leg)."""
        mission = self.pilot.mission
        leg = mission.leg
        if mission.phase not in TRACKED_PHASES or leg is None or not self.platform.stepped:
            return None
        lat0, lon0, _ = self.vehicle.home
        lat, lon = self.platform.point_positions()[leg.point - 1]
        pn, pe = flat_earth_offset(lat0, lon0, lat, lon)
        hook = self.vehicle.hook()
        return math.hypot(hook.north_m - pn, hook.east_m - pe)

    def aligned(self, now: float) -> bool:
        """In a low phase, or aligned as the mission judges it before it descends: a descent
        allowed (fresh targets, good GPS, platform not turning hard), within the align
        tolerance of the predicted point, at the align speed tolerance, at height."""
        mission = self.pilot.mission
        if mission.phase is not Phase.ALIGN:
            return True
        leg, pos = mission.leg, mission.world.position
        if leg is None or pos is None or mission.guidance.fix is None:
            return False
        dist, rel = alignment(mission.guidance, leg.point, pos, mission.world.position_s)
        cfg = mission.cfg
        return (
            mission.descent_allowed(now)
            and dist <= cfg.align_tolerance_m
            and rel <= cfg.align_speed_tolerance_m_s
            and mission.at_height()
        )

    def sample(self, now: float) -> None:
        err = self.error_m()
        if err is None:
            return
        self.by_phase.setdefault(self.pilot.mission.phase.value, []).append(err)
        if self.aligned(now):
            self.errors_m.append(err)

    async def run(self) -> None:
        await every(1.0 / SAMPLE_HZ, self.sample)

    def figures(self) -> dict[str, float | None]:
        return tracking_figures(self.errors_m)

    def low_figures(self) -> dict[str, float | None]:
        """Over every sample of descend, grab and release (the issue's measure of tracking)."""
        return tracking_figures([e for p in LOW_PHASES for e in self.by_phase.get(p, [])])

    def phase_figures(self) -> dict[str, dict[str, float | None]]:
        return {phase: tracking_figures(errs) for phase, errs in self.by_phase.items()}
