"""Whole cargo runs on plain ``now`` floats: four buckets delivered in both flavours."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from bridge.mission import MotorInterlock, Phase

Factory = Callable[..., Any]


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
@pytest.mark.parametrize("turn", [0.0, 2.0])
def test_four_buckets_delivered(world_factory: Factory, flavor: str, turn: float) -> None:
    w = world_factory(flavor=flavor, turn_deg_s=turn)
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)
    rep = w.mission.report
    assert rep.delivered == [1, 2, 3, 4]
    assert rep.skipped == [] and rep.dropped == []
    assert rep.grab_attempts == 4
    assert not w.heli.armed
    states = w.states()
    if flavor == "ardupilot":
        assert states[:8] == [
            "preflight",
            "set_guided",
            "arming",
            "interlock",
            "runup",
            "takeoff",
            "climb_out",
            "transit",
        ]
    else:
        assert states[:7] == [
            "preflight",
            "arming",
            "takeoff",
            "climb_out",
            "offboard_prep",
            "offboard",
            "transit",
        ]
    assert states[-3:] == ["returning", "landing", "done"]
    # An accepted LAND is not sent again, nor alarmed as unacknowledged, while it descends.
    assert sum(type(c).__name__ == "Land" for c in w.commands) == 1
    assert "landing not acknowledged" not in w.names("alarm")
    if flavor == "ardupilot":  # the interlock goes low again once the heli is down
        assert w.commands[-1] == MotorInterlock(False)
