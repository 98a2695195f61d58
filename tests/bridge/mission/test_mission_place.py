"""At the deck the gripper acts only after the hook has been within the place tolerance for the
dwell: a hook pushed off the point before the dwell ends opens nothing, and the helicopter
climbs back to realign and tries again (counted), so no bucket is released off target."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest

from bridge.mission import Gripper, Phase

Factory = Callable[..., Any]


def _gripper_commands(w: Any, since: float) -> list[bool]:
    out: list[bool] = []
    t = 0.0
    for cmd in w.commands:
        if hasattr(cmd, "time_s"):
            t = cmd.time_s
        if isinstance(cmd, Gripper) and t >= since:
            out.append(cmd.grab)
    return out


def _push_off(w: Any, after_s: float, off_m: float) -> None:
    """Step on; from ``after_s`` into the phase the helicopter is held ``off_m`` east of where
    it would be (a gust the autopilot does not catch), until the phase is left."""
    phase, start = w.mission.phase, w.now
    while w.mission.phase is phase and w.now - start < 10.0:
        w.step()
        if w.now - start >= after_s:
            w.heli.east_m = w.heli.target[1] + off_m


@pytest.mark.parametrize(("phase", "leg"), [(Phase.RELEASE, 1), (Phase.GRAB, 0)])
def test_hook_off_the_point_at_the_dwells_end_opens_nothing(
    world_factory: Factory, phase: Phase, leg: int
) -> None:
    w = world_factory(place_dwell_s=0.5, place_tolerance_m=0.15)
    w.operator("start")
    w.run(lambda w: w.mission.phase is phase and w.mission.leg_index == leg, max_s=200)
    entered, n_before = w.now, sum(isinstance(c, Gripper) for c in w.commands)
    _push_off(w, after_s=0.3, off_m=0.3)  # inside for 0.3 s, outside when the 0.5 s ends
    assert w.mission.phase is Phase.ALIGN  # climbed back to realign
    assert sum(isinstance(c, Gripper) for c in w.commands) == n_before  # nothing opened
    rep = w.mission.report
    assert rep.realigns == 1 and rep.place_attempts == 0
    assert rep.grab_attempts == (0 if phase is Phase.GRAB else 1)
    note = next(r for r in w.records if r.name == "not settled" and r.time_s >= entered)
    assert "off the point (place tolerance 0.15 m): gripper not opened" in note.detail
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=900)
    assert rep.delivered == [1, 2, 3, 4] and rep.dropped == [] and rep.place_attempts == 4


def test_release_waits_for_the_dwell_inside_the_tolerance(world_factory: Factory) -> None:
    w = world_factory(place_dwell_s=0.5)
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.RELEASE, max_s=200)
    entered = w.now
    w.run(lambda w: any(isinstance(c, Gripper) and not c.grab for c in w.commands), max_s=5)
    assert w.now - entered >= 0.5
    assert w.mission.waiting_for == "the gripper's report" or w.mission.phase is Phase.CLIMB


def test_waiting_for_names_the_refusal(world_factory: Factory) -> None:
    """A platform turning harder than the descent gate allows: ALIGN says why it waits."""
    w = world_factory(turn_deg_s=20.0)
    w.operator("start")
    w.run(lambda w: w.mission.phase in (Phase.TRANSIT, Phase.ALIGN), max_s=200)
    w.run(lambda w: "turning" in w.mission.waiting_for, max_s=5)
    assert w.mission.waiting_for.startswith("descent refused: platform turning +20.0 deg/s")
    assert w.mission.phase is not Phase.DESCEND


def _lagging(w: Any, seconds: float, behind_m: float) -> None:
    """Step on with the helicopter held ``behind_m`` behind its set-point along the platform's
    heading (a helicopter whose controller trails a turning point), while over a leg."""
    end = w.now + seconds
    while w.now < end:
        w.step()
        if w.heli.target is not None and w.mission.phase is Phase.ALIGN:
            psi = math.radians(w.platform.heading_deg)
            w.heli.north_m = w.heli.target[0] - behind_m * math.cos(psi)
            w.heli.east_m = w.heli.target[1] - behind_m * math.sin(psi)


@pytest.mark.parametrize("turn_deg_s", [8.0, 0.0])
def test_the_trim_leads_a_helicopter_that_trails_a_turning_point(
    world_factory: Factory, turn_deg_s: float
) -> None:
    w = world_factory(turn_deg_s=turn_deg_s, align_dwell_s=60.0)  # stay in ALIGN
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.ALIGN, max_s=200)
    _lagging(w, 6.0, behind_m=0.2)
    forward, right = w.mission.ctx.trim_m
    if turn_deg_s:
        # the set-point is led forward, against the error, by up to what it was behind
        assert 0.1 < forward <= 0.2 + 1e-6 and abs(right) < 0.05
    else:  # on a straight the autopilot's own integrators are left to it
        assert (forward, right) == (0.0, 0.0)
