"""The drag attack on a whole mission (issue 11): frames at 150 Hz, each a little further off.

The mission runs in the closed world of mission_world.py on plain ``now`` floats. Between two
20 Hz steps the attacker's frames arrive at 150 Hz, each 0.3-0.5 m further east than the last
(the platform drives north), claiming the genuine velocity and heading. Every set-point the
mission sends is measured against the genuine point it is meant to follow.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import pytest
from mission_world import World

from bridge.mission import Phase, SendSetPoint, TargetsIn
from bridge.mission.commands import Command
from protocol.geodesy import local_offset, local_point

Factory = Callable[..., Any]
MAX_SPEED = 5.0  # GuidanceConfig.max_platform_speed_m_s
BAND_M = 0.5 + 0.3  # the gate's margin, plus the helicopter's own tracking of a moving point


@dataclass
class Watch:
    """Every set-point after the attack began: (time, north_m, east_m) off the genuine point."""

    began: float
    offsets: list[tuple[float, float, float]] = field(default_factory=list)

    def see(self, w: World, commands: list[Command], now: float, dt: float = 0.0) -> None:
        point = w.mission.track_point()
        if point is None:
            return
        truth = replace(w.platform)
        truth.step(dt)
        lat, lon = truth.points()[point - 1]
        for c in commands:
            if isinstance(c, SendSetPoint):
                sp = c.setpoint
                n, e = local_offset(lat, lon, sp.lat_deg, sp.lon_deg)
                self.offsets.append((now, n, e))

    def worst_excess_m(self) -> float:
        """How far any set-point went beyond the band plus what the platform could move."""
        return max(
            math.hypot(n, e) - (BAND_M + MAX_SPEED * (t - self.began)) for t, n, e in self.offsets
        )

    def worst_cross_m(self) -> float:
        """The largest east (drag-direction) distance of a set-point from the genuine point."""
        return max(abs(e) for _, _, e in self.offsets)


def _attack(w: World, seconds: float, genuine: bool, rng: random.Random) -> Watch:
    """Run ``seconds`` of the drag, with or without the genuine stream beside it."""
    watch = Watch(w.now)
    if not genuine:
        cut = w.now
        w.targets_off = lambda t: cut <= t < cut + seconds
    shift, k, end = 0.0, 0, w.now + seconds
    while w.now < end - 1e-9:
        start = w.now
        while (at := watch.began + k / 150.0) < start + w.dt - 1e-9:
            k += 1
            if at <= start:
                continue
            truth = replace(w.platform)
            truth.step(at - start)
            t = truth.targets(0)
            shift += rng.uniform(0.3, 0.5)
            pts = tuple(local_point(lat, lon, 0.0, shift) for lat, lon in t.points)
            out = w.mission.handle(TargetsIn(replace(t, points=pts), at), at)
            w.commands += out
            for cmd in out:
                w.apply(cmd)
            watch.see(w, out, at, at - start)
        mid = len(w.commands)
        w.step()
        watch.see(w, w.commands[mid:], w.now)
    return watch


def _start_and_reach(w: World, phase: Phase, leg: int = 0) -> None:
    w.operator("start")
    w.run(lambda w: w.mission.phase is phase and w.mission.leg_index == leg, max_s=200)


def _states_since(w: World, t: float) -> list[str]:
    return [r.name for r in w.records if r.kind == "state" and r.time_s >= t]


@pytest.mark.parametrize("genuine", [True, False], ids=["beside-genuine", "alone"])
def test_a_drag_attack_holds_and_never_drags_the_setpoint(
    world_factory: Factory, genuine: bool
) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.DESCEND)
    for _ in range(60):  # 3 s into the descent
        w.step()
    low = w.heli.alt_m
    watch = _attack(w, 8.0, genuine, random.Random(7))
    began = watch.began

    # the descent was left at once, and the episode ended in the hold
    states = _states_since(w, began)
    assert states[0] == "align" and states[-1] == "hold"
    assert not {"descend", "grab", "release"} & set(states)
    first = next(r for r in w.records if r.kind == "state" and r.time_s >= began)
    assert first.time_s - began < 0.05
    assert w.mission.phase is Phase.HOLD
    assert w.heli.alt_m > low + 1.0  # climbed to safety
    # one disagreement alarm, then the stale and missing path
    alarms = [r.name for r in w.records if r.kind == "alarm" and r.time_s >= began]
    assert alarms.count("target jump") == 1
    assert alarms.index("target jump") < alarms.index("targets stale")
    assert alarms.index("targets stale") < alarms.index("targets missing")
    assert alarms.count("targets missing") == 1
    # no set-point further from the genuine point than the platform could have moved...
    assert len(watch.offsets) > 50
    assert watch.worst_excess_m() <= 0.0
    # ...and in practice never dragged sideways at all
    assert watch.worst_cross_m() < 0.6

    if genuine:  # the attack stops: the episode closes, and the operator resumes
        w.run(lambda w: "targets agree again" in w.names("info"), max_s=3)
        w.operator("resume")
        w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)
        assert w.mission.report.delivered == [1, 2, 3, 4]


def test_a_genuine_jump_settles_glides_and_the_mission_goes_on(world_factory: Factory) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.ALIGN, leg=1)
    jumped = w.now
    w.platform.east_m += 6.0  # the points really are 6 m east now (a new survey, a re-fix)
    start = len(w.commands)
    w.run(lambda w: "targets re-anchored" in w.names("info"), max_s=5)
    settled = w.now
    assert 3.0 <= settled - jumped <= 3.1
    assert w.names("alarm").count("target jump") == 1
    assert "targets missing" not in w.names("alarm")
    for _ in range(100):  # 5 s of gliding and realigning
        w.step()
    sps = [
        (c.setpoint.time_s, c.setpoint)
        for c in w.commands[start:]
        if isinstance(c, SendSetPoint) and c.setpoint.time_s >= settled
    ]
    # the guidance set-points glide: east at no more than the glide speed (2 m/s), after
    # the margin (0.5 m) at once; the platform itself drives north
    home = w.mission.home
    east = [
        (t, local_offset(home.lat_deg, home.lon_deg, sp.lat_deg, sp.lon_deg)[1])
        for t, sp in sps
        if sp.v_north_m_s > 1.0
    ]
    assert len(east) > 50
    t0, e0 = east[0]
    for t, e in east:
        assert e - e0 <= 0.5 + 2.0 * (t - t0) + 0.05
    assert east[-1][1] - e0 > 4.0  # and it got there
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)
    assert w.mission.report.delivered == [1, 2, 3, 4]


def test_a_single_spoofed_frame_is_rejected_and_the_mission_carries_on(
    world_factory: Factory,
) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.TRANSIT, leg=1)
    w.spoof_at = {round(w.now / w.dt) + 2}
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)
    assert w.names("alarm").count("target jump") == 1
    assert "targets stale" not in w.names("alarm")
    assert "targets agree again" in w.names("info")
    assert w.mission.report.delivered == [1, 2, 3, 4]


def test_a_flood_of_plausible_frames_does_not_flood_the_vehicle_link(
    world_factory: Factory,
) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.TRANSIT, leg=1)
    start, began = len(w.commands), w.now
    for _ in range(40):  # 2 s of 150 Hz copies 0.2 m east, within the margin, beside the stream
        t0 = w.now
        for k in range(1, 8):
            at = t0 + k / 150.0
            truth = replace(w.platform)
            truth.step(at - t0)
            t = truth.targets(0)
            pts = tuple(local_point(lat, lon, 0.0, 0.2) for lat, lon in t.points)
            out = w.mission.handle(TargetsIn(replace(t, points=pts), at), at)
            w.commands += out
            for cmd in out:
                w.apply(cmd)
        w.step()
    sent = [c for c in w.commands[start:] if isinstance(c, SendSetPoint)]
    assert len(sent) <= 40 * (w.now - began) + 1  # at most 40 Hz, not 170
    assert "target jump" not in w.names("alarm")  # within the margin: plausible, accepted
