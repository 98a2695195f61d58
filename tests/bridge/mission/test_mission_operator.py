"""Operator actions (pause, resume, skip, abort, start) in each phase."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest

from bridge.mission import Disarm, Phase
from protocol.geodesy import local_offset

Factory = Callable[..., Any]

#: (phase, leg index) pairs the operator acts in; legs 0-1 are bucket 1, 2-3 bucket 2.
GROUND = [Phase.PREFLIGHT, Phase.SET_GUIDED, Phase.ARMING, Phase.RUNUP]
AIR = [
    (Phase.CLIMB_OUT, 0),
    (Phase.TRANSIT, 0),
    (Phase.ALIGN, 0),
    (Phase.DESCEND, 0),
    (Phase.CLIMB, 1),
    (Phase.TRANSIT, 1),
    (Phase.DESCEND, 1),
]


def _reach(w: Any, phase: Phase, leg: int = 0) -> None:
    w.operator("start")
    w.run(lambda w: w.mission.phase is phase and w.mission.leg_index == leg, max_s=200)


def _finish(w: Any) -> None:
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=900)


def _states_after(w: Any, n: int) -> list[str]:
    return [r.name for r in w.records[n:] if r.kind == "state"]


def _horizontal(w: Any, a: Any, b: Any) -> float:
    return math.hypot(*local_offset(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg))


@pytest.mark.parametrize(("phase", "leg"), AIR)
def test_pause_holds_in_the_air_then_resumes(
    world_factory: Factory, phase: Phase, leg: int
) -> None:
    w = world_factory()
    _reach(w, phase, leg)
    w.operator("pause")
    w.step()
    assert w.mission.phase is Phase.HOLD
    for _ in range(100):
        w.step()
    before = w.heli.position()
    for _ in range(100):  # 5 s more: the helicopter holds still
        w.step()
    assert w.mission.phase is Phase.HOLD
    assert _horizontal(w, before, w.heli.position()) < 0.05
    assert w.heli.alt_m >= w.mission.alt_for(w.mission.cfg.transit_height_m) - 0.3
    n = len(w.records)
    w.operator("resume")
    w.step()
    assert _states_after(w, n)[0] in ("transit", "climb", "climb_out")
    _finish(w)
    assert w.mission.report.delivered == [1, 2, 3, 4]


@pytest.mark.parametrize("phase", GROUND)
def test_pause_on_the_ground_then_resumes(world_factory: Factory, phase: Phase) -> None:
    w = world_factory()
    _reach(w, phase)
    w.operator("pause")
    for _ in range(100):
        w.step()
    assert w.mission.phase is Phase.HOLD
    assert w.heli.alt_m == pytest.approx(10.0)
    n = len(w.records)
    w.operator("resume")
    w.step()
    assert _states_after(w, n)[0] == phase.value
    _finish(w)
    assert w.mission.report.delivered == [1, 2, 3, 4]


@pytest.mark.parametrize("phase", GROUND)
def test_abort_on_the_ground_disarms(world_factory: Factory, phase: Phase) -> None:
    w = world_factory()
    _reach(w, phase)
    armed = w.heli.armed
    w.operator("abort")
    w.step()
    assert w.mission.phase is Phase.ABORTED
    assert any(isinstance(c, Disarm) for c in w.commands) == armed
    assert not w.heli.armed


@pytest.mark.parametrize(("phase", "leg"), [*AIR, (Phase.HOLD, 0)])
def test_abort_in_the_air_returns_and_lands(world_factory: Factory, phase: Phase, leg: int) -> None:
    w = world_factory()
    if phase is Phase.HOLD:
        _reach(w, Phase.DESCEND, 0)
        w.operator("pause")
        w.step()
    else:
        _reach(w, phase, leg)
    n = len(w.records)
    w.operator("abort")
    w.step()
    assert _states_after(w, n)[0] == "returning"
    _finish(w)
    home = w.mission.home
    assert _horizontal(w, home, w.heli.position()) < 1.0 and not w.heli.armed
    assert w.mission.report.delivered == []


def test_abort_while_returning_or_landing_is_ignored(world_factory: Factory) -> None:
    w = world_factory()
    _reach(w, Phase.DESCEND)
    w.operator("abort")
    w.step()
    w.operator("abort")
    w.step()
    assert w.mission.phase is Phase.RETURNING and "abort ignored" in w.names("info")
    w.run(lambda w: w.mission.phase is Phase.LANDING, max_s=60)
    w.operator("abort")
    w.step()
    assert w.names("info").count("abort ignored") == 2


@pytest.mark.parametrize(
    ("phase", "leg"), [(Phase.TRANSIT, 0), (Phase.ALIGN, 0), (Phase.DESCEND, 0)]
)
def test_skip_in_a_grab_leg(world_factory: Factory, phase: Phase, leg: int) -> None:
    w = world_factory()
    _reach(w, phase, leg)
    n = len(w.records)
    w.operator("skip")
    w.step()
    assert _states_after(w, n)[0] == "climb" and w.mission.leg is not None
    assert w.mission.leg.bucket == 2
    _finish(w)
    assert w.mission.report.skipped == [1] and w.mission.report.delivered == [2, 3, 4]


def test_skip_while_carrying_is_refused(world_factory: Factory) -> None:
    w = world_factory()
    _reach(w, Phase.TRANSIT, 1)
    w.operator("skip")
    w.step()
    assert "skip refused" in w.names("info") and w.mission.phase is Phase.TRANSIT
    _finish(w)
    assert w.mission.report.delivered == [1, 2, 3, 4]


def test_skip_before_take_off_and_in_hold(world_factory: Factory) -> None:
    w = world_factory()
    _reach(w, Phase.PREFLIGHT)
    w.operator("skip")
    w.run(lambda w: w.mission.phase is Phase.ALIGN, max_s=60)
    w.operator("pause")
    w.step()
    w.operator("skip")
    w.step()
    n = len(w.records)
    w.operator("resume")
    w.step()
    assert _states_after(w, n)[0] == "climb"
    _finish(w)
    assert w.mission.report.skipped == [1, 2] and w.mission.report.delivered == [3, 4]


def test_start_twice_and_actions_when_idle(world_factory: Factory) -> None:
    w = world_factory()
    w.operator("pause")
    w.step()
    assert w.mission.phase is Phase.IDLE and "pause ignored" in w.names("info")
    w.operator("start")
    w.step()
    w.operator("start")
    w.step()
    assert "start ignored" in w.names("info")
    w.operator("resume")
    w.step()
    assert "resume ignored" in w.names("info")
    assert w.names("operator") == ["pause", "start", "start", "resume"]
