"""The whole cargo run against the real simulators (sim_vehicle), PX4 flavour.

Bytes go through the MAVLink adapters both ways; the platform's frames are the simulator's own.
The tracking figures are the hook's horizontal distance to the true bucket point while
descending, grabbing or releasing, with RTK GPS at 2 m/s.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from bridge.mission import Phase

sys.path.insert(0, str(Path(__file__).parent))
from sim_loop import SimRun

pytestmark = pytest.mark.slow


def _rms(xs: list[float]) -> float:
    return math.sqrt(sum(x * x for x in xs) / len(xs))


def test_four_buckets_with_the_px4_heli() -> None:
    run = SimRun(flavor="px4")
    run.start()
    run.run_until(Phase.DONE, max_s=500)
    rep = run.mission.report
    assert run.mission.phase is Phase.DONE, run.records[-5:]
    assert rep.delivered == [1, 2, 3, 4] and rep.grab_attempts == 4
    assert run.platform is not None and run.heli.cargo is not None
    assert run.heli.cargo.log.as_dict()["delivered"] == [1, 2, 3, 4]
    # the offboard proof of life ran before OFFBOARD was asked for
    states = [r for r in run.records if r.kind == "state"]
    prep = next(r for r in states if r.name == "offboard_prep")
    switch = next(r for r in states if r.name == "offboard")
    assert switch.time_s - prep.time_s >= run.mission.cfg.offboard_prestream_s
    assert "Failsafe" not in " ".join(run.heli.statustexts)
    errors = sorted(run.errors_m)
    rms, p95 = _rms(errors), errors[int(0.95 * len(errors))]
    print(f"px4 tracking: rms {rms:.3f} m, p95 {p95:.3f} m over {len(errors)} samples")
    assert rms < 0.05 and p95 < 0.10


def test_platform_link_cut_for_long_lands() -> None:
    run = SimRun(flavor="px4", mission_kw={"missing_action": "land"})
    run.start()
    run.run_until(Phase.ALIGN, max_s=200)
    run.targets_cut = (run.now, run.now + 1000.0)
    run.run_until(Phase.DONE, max_s=60)
    assert run.mission.phase is Phase.DONE and "targets missing" in run.names("alarm")
    assert not run.heli.flight.armed
    # PX4 stayed in OFFBOARD on the set-point stream until the landing was commanded
    assert "Failsafe" not in " ".join(run.heli.statustexts)
