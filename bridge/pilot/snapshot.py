"""What the pilot shows: a snapshot of the mission, free of any console or storage type.

``mission_snapshot(mission, now, setpoint, alarms)`` reads a ``Mission`` (its phase, leg,
report, what it waits for and what it knows of the helicopter) and returns a frozen
``PilotSnapshot`` with the active ``alarms``; the console builds its MissionView from it, the
demo's report from its counts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from bridge.guidance.setpoint import SetPoint
from bridge.mission import Mission, Phase
from bridge.mission.phases import LEG_PHASES
from bridge.mission.state import alignment

BucketState = str  # "waiting", "carried", "delivered", "skipped" or "dropped"


@dataclass(frozen=True, slots=True)
class PilotSnapshot:
    """The mission at one moment, as the operator sees it."""

    time_s: float
    phase: str
    bucket: int | None
    carrying: bool
    delivered: int
    total: int
    attempts: int
    elapsed_s: float
    alarms: tuple[str, ...]  # the active ones, oldest first
    buckets: tuple[BucketState, ...]
    setpoint: SetPoint | None
    tracking_error_m: float | None
    finished: bool
    waiting_for: str = ""  # what the phase waits for (``bridge.mission.waiting``)
    #: The platform link's latency the mission flies with, and whether it is the online
    #: estimate (else the configured value).
    latency_s: float = 0.0
    latency_estimated: bool = False


def bucket_states(mission: Mission, carrying: int | None) -> tuple[BucketState, ...]:
    """Buckets 1-4: waiting, carried, delivered, skipped or dropped."""
    rep = mission.report
    out: list[BucketState] = []
    for b in range(1, 5):
        if b in rep.delivered:
            out.append("delivered")
        elif b in rep.dropped:
            out.append("dropped")
        elif b in rep.skipped or b not in mission.cfg.buckets:
            out.append("skipped")
        elif b == carrying:
            out.append("carried")
        else:
            out.append("waiting")
    return tuple(out)


def carried_bucket(mission: Mission) -> int | None:
    """The bucket on the hook: grabbed on this bucket's grab leg, not yet released."""
    leg = mission.leg
    if leg is None or leg.action != "release":
        return None
    done = mission.report
    if leg.bucket in done.delivered or leg.bucket in done.dropped or leg.bucket in done.skipped:
        return None
    return leg.bucket


def tracking_estimate_m(mission: Mission) -> float | None:
    """The helicopter's distance to its leg's point, predicted to when its position was heard
    (None when not over a leg): the tracking error as the pilot can know it."""
    leg, pos = mission.leg, mission.world.position
    if mission.phase not in LEG_PHASES or leg is None or pos is None:
        return None
    if mission.guidance.fix is None:
        return None
    return alignment(mission.guidance, leg.point, pos, mission.world.position_s)[0]


def mission_snapshot(
    mission: Mission, now: float, setpoint: SetPoint | None, alarms: Sequence[str]
) -> PilotSnapshot:
    """The snapshot of ``mission`` at ``now``."""
    rep = mission.report
    carrying = carried_bucket(mission)
    started = rep.started_s
    end = rep.finished_s if rep.finished_s is not None else now
    leg = mission.leg
    finished = mission.phase in (Phase.DONE, Phase.ABORTED, Phase.FAILED)
    return PilotSnapshot(
        time_s=now,
        phase=mission.phase.value,
        bucket=None if leg is None or finished else leg.bucket,
        carrying=carrying is not None,
        delivered=len(rep.delivered),
        total=len(mission.cfg.buckets),
        attempts=rep.grab_attempts,
        elapsed_s=0.0 if started is None else max(end - started, 0.0),
        alarms=tuple(alarms),
        waiting_for=mission.waiting_for,
        buckets=bucket_states(mission, carrying),
        setpoint=setpoint,
        tracking_error_m=tracking_estimate_m(mission),
        finished=finished,
        latency_s=mission.guidance.latency_s,
        latency_estimated=mission.guidance.latency_estimated,
    )
