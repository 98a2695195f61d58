"""The whole cargo run against the real simulators (sim_vehicle), ArduPilot flavour.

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


def test_four_buckets_with_the_ardupilot_heli() -> None:
    run = SimRun(flavor="ardupilot")
    run.start()
    run.run_until(Phase.DONE, max_s=500)
    rep = run.mission.report
    assert run.mission.phase is Phase.DONE, run.records[-5:]
    assert rep.delivered == [1, 2, 3, 4] and rep.grab_attempts == 4
    assert run.platform is not None and run.heli.cargo is not None
    assert run.heli.cargo.log.as_dict()["delivered"] == [1, 2, 3, 4]
    # the heli was armed with the interlock low, then ran its rotor up before the take-off
    texts = run.heli.statustexts
    assert texts.index("Motor interlock disabled") < texts.index("Arming motors")
    assert texts.index("Rotor run-up complete") < texts.index("Takeoff complete")
    errors = sorted(run.errors_m)
    rms, p95 = _rms(errors), errors[int(0.95 * len(errors))]
    print(f"ardupilot tracking: rms {rms:.3f} m, p95 {p95:.3f} m over {len(errors)} samples")
    assert rms < 0.05 and p95 < 0.10


def test_platform_link_cut_mid_descent_then_back() -> None:
    run = SimRun(flavor="ardupilot")
    run.start()
    run.run_until(Phase.DESCEND, max_s=200)
    for _ in range(400):  # 2 s into the descent
        run.step()
    low = run.heli.flight.dyn.u
    cut = run.now
    run.targets_cut = (cut, cut + 3.0)
    run.run_until(lambda r: r.now >= cut + 2.5, max_s=3)
    assert run.mission.phase is Phase.ALIGN and "targets stale" in run.names("alarm")
    assert run.mission.report.grab_attempts == 0
    assert run.heli.flight.dyn.u > low + 0.3  # it climbed instead of descending blind
    run.run_until(lambda r: r.mission.report.grab_attempts > 0, max_s=120)
    assert run.mission.report.grab_attempts == 1 and run.mission.leg_index == 1
    assert "targets fresh again" in run.names("info")
