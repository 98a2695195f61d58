"""What the mission knows of the world: the latest platform and vehicle state, kept from events.

A plain mutable holder, updated by ``Mission.handle``; the checks that read it (preflight,
alignment, freshness) are functions here, so the state machine itself stays about phases.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from bridge.guidance.targeting import Guidance
from bridge.mission.config import MissionConfig
from bridge.mission.events import VehiclePosition
from protocol.geodesy import local_offset
from protocol.messages import FIX_NAMES, Status, Survey


@dataclass(slots=True)
class World:
    """The latest of everything, with the ``now`` it was heard at."""

    status: Status | None = None
    survey: Survey | None = None
    heartbeat_s: float | None = None
    armed: bool = False
    mode: str = ""
    position: VehiclePosition | None = None
    position_s: float = 0.0  # when the position was heard
    vehicle_fix: int = 0
    ekf_ready: bool = False
    #: The autopilot's pre-arm checks (SYS_STATUS): None until it reports them.
    prearm_ok: bool | None = None
    prearm_s: float = -math.inf  # when they were last reported
    prearm_text: str = ""  # the last "PreArm: ..." STATUSTEXT
    #: ArduPilot heli: the motor interlock is known to be low (its lowering acknowledged).
    interlock_low: bool = False
    params: dict[str, float] = field(default_factory=dict)
    #: The latest STATUSTEXTs as (when, severity, text): a refusal's reason is among them.
    texts: deque[tuple[float, int, str]] = field(default_factory=lambda: deque(maxlen=16))


def deck_alt_m(cfg: MissionConfig, world: World) -> float | None:
    """The deck's height above mean sea level: configured, or from STATUS's antenna altitude."""
    if cfg.deck_alt_m is not None:
        return cfg.deck_alt_m
    if world.status is None:
        return None
    return world.status.antenna_alt_m - cfg.antenna_above_deck_m


def platform_gps_ok(cfg: MissionConfig, world: World) -> bool:
    """The platform's fix is one the mission flies with (``platform_min_fix``, RTK float)."""
    return world.status is not None and world.status.fix_type >= cfg.platform_min_fix


def platform_gps_problem(cfg: MissionConfig, world: World) -> str:
    least = FIX_NAMES.get(cfg.platform_min_fix, str(cfg.platform_min_fix))
    if world.status is None:
        return "platform GPS fix unknown (no STATUS)"
    fix = world.status.fix_type
    return f"platform GPS {FIX_NAMES.get(fix, str(fix))}: no descent ({least} or better needed)"


def survey_matches(world: World) -> bool:
    """A survey is loaded on the platform and it is the one the station holds."""
    s, v = world.status, world.survey
    return (
        s is not None and v is not None and s.survey_loaded and (v.survey_id & 0xFF) == s.survey_id
    )


def heartbeat_ok(cfg: MissionConfig, world: World, now: float) -> bool:
    return world.heartbeat_s is not None and now - world.heartbeat_s <= cfg.heartbeat_timeout_s


def preflight_problems(
    cfg: MissionConfig, world: World, guidance: Guidance, now: float
) -> list[str]:
    """The preflight checks that do not pass yet (empty when the mission may arm)."""
    problems: list[str] = []
    if guidance.age_s(now) > cfg.target_stale_s:
        problems.append("platform link not fresh")
    if not platform_gps_ok(cfg, world):
        problems.append(platform_gps_problem(cfg, world))
    if not survey_matches(world):
        problems.append("survey not loaded or not matching the platform's survey_id")
    if deck_alt_m(cfg, world) is None:
        problems.append("deck altitude unknown")
    if not heartbeat_ok(cfg, world, now):
        problems.append("no vehicle heartbeat")
    if world.position is None:
        problems.append("no vehicle position")
    if world.vehicle_fix < cfg.vehicle_min_fix:
        problems.append(f"vehicle GPS fix below {cfg.vehicle_min_fix}")
    if cfg.ekf_required and not world.ekf_ready:
        problems.append("EKF not ready")
    return problems + prearm_problems(cfg, world)


def prearm_problems(cfg: MissionConfig, world: World) -> list[str]:
    """The autopilot's own readiness: ArduPilot's heli interlock lowered (its pre-arm checks do
    not run while it is engaged), and the pre-arm checks passing where they are reported."""
    problems: list[str] = []
    if cfg.flavor == "ardupilot" and not world.interlock_low and not world.armed:
        problems.append("motor interlock not lowered")
    if world.prearm_ok is False:
        why = f" ({world.prearm_text})" if world.prearm_text else ""
        problems.append(f"vehicle pre-arm checks not passing{why}")
    return problems


def horizontal_m(lat0: float, lon0: float, lat1: float, lon1: float) -> float:
    dn, de = local_offset(lat0, lon0, lat1, lon1)
    return math.hypot(dn, de)


def alignment(
    guidance: Guidance, point: int, pos: VehiclePosition, at_s: float
) -> tuple[float, float]:
    """(horizontal distance, relative speed) of the helicopter to the point, both at ``at_s``.

    ``at_s`` is when the position was heard: the point is predicted to that moment, so a
    position report that is a few tens of milliseconds old is not mistaken for a drift.
    """
    p = guidance.predict(point, at_s)
    dist = horizontal_m(p.lat_deg, p.lon_deg, pos.lat_deg, pos.lon_deg)
    rel = math.hypot(pos.v_north_m_s - p.v_north_m_s, pos.v_east_m_s - p.v_east_m_s)
    return dist, rel
