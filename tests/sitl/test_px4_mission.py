"""The four-bucket mission on real PX4 (SITL with SIH) through each backend, each DO_GRIPPER
judged on PX4's ground truth.

The production path: ``deckhand bridge --flavor px4`` (``--backend pymavlink --mode offboard``
or ``--backend mavsdk``) and ``deckhand sim platform`` as subprocesses, PX4 on its offboard
link, at real time (MAVSDK keeps real time: the bridge refuses ``--speedup`` with it), the
demo's set-up (``DEMO_SETUP``: 1 m/s descents, a 0.5 s dwell, as the ArduPilot mission test)
and the rig's defaults (hook 1 m, antenna 0.6 m above the deck); PX4's accepted DO_GRIPPER
is the gripper's outcome (``PX4_RIG``). SIH has no gripper, so the
cargo rules are the test's: each DO_GRIPPER the bridge sent (its recorded outgoing bytes), at
the moment it sent it, is judged on SIH's true position (HIL_STATE_QUATERNION from the
ground-truth port, the vehicle's body; the hook hangs ``HOOK_M`` below it) against the
platform's true point, replayed from its seed (``sim_vehicle.sitl.truth.judge_truth``: within
0.25 m; for a grab also within 0.2 m of the handle's height and under 0.3 m/s against the
deck). A mission takes about 7 minutes.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from bridge_run import BridgeRun, records
from px4_sitl import Px4Sitl, platform_takeoff_point

from gcs.demo.tracking import tracking_figures
from sim_vehicle.sitl.flight import DEMO_SETUP, PX4_RIG
from sim_vehicle.sitl.truth import Case, Flown, judge_truth

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(1500)]

BACKENDS = {
    "pymavlink": ("--backend", "pymavlink", "--mode", "offboard"),
    "mavsdk": ("--backend", "mavsdk", "--mode", "offboard"),
}
#: The rig's hook (bridge/rig.py), which the bridge flies with by default.
HOOK_M = 1.0
#: Real seconds the whole mission may take (DECKHAND_PX4_MISSION_S to change): the mission
#: is about 420 s where each straight gets its descent.
MISSION_S = float(os.environ.get("DECKHAND_PX4_MISSION_S", "1200"))


def fly_mission(px4: Px4Sitl, tmp: Path, backend: str) -> tuple[BridgeRun, Flown, int]:
    """The whole mission through ``backend``: the run, its truth and the bridge's exit."""
    run = BridgeRun(tmp, px4.vehicle_url, *BACKENDS[backend], *DEMO_SETUP, *PX4_RIG)
    deadline = time.monotonic() + MISSION_S
    try:
        while run.alive() and time.monotonic() < deadline:  # it exits once done and disarmed
            time.sleep(1.0)
    finally:
        code = run.stop()
    assert px4.truth is not None
    epoch = time.time() - time.monotonic()  # the truth's arrival on the bridge's clock
    truth = [(s.t + epoch, s.lat_deg, s.lon_deg, s.alt_m) for s in px4.truth.samples]
    return run, judge_truth(run.db, truth, Case(), platform_takeoff_point(), HOOK_M), code


@pytest.mark.xfail(
    reason="measured on PX4 SITL (SIH), pymavlink: 4-6 descents and 2-4 arrivals at the deck in "
    "420-480 s, none settled within the place tolerance (0.2-0.4 m, 0.3-0.5 m/s off PX4's own "
    "estimate), no DO_GRIPPER sent, 0/4 delivered (docs/guidance.md, Real PX4); not run by "
    "default (up to 20 minutes a backend): pytest --runxfail tests/sitl/test_px4_mission.py",
    run=False,
)
@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_the_four_buckets_are_delivered_on_px4_each_gripper_on_its_point(
    px4: Px4Sitl, tmp_path: Path, backend: str
) -> None:
    run, flown, code = fly_mission(px4, tmp_path, backend)
    said = records(run.db, "state", "alarm", "info")
    print(f"{backend}: low phases {tracking_figures(flown.low_errors_m)}")
    for c in flown.checks:
        print(
            f"  {c.action:7} bucket {c.bucket} point {c.point} at {c.t_s:6.1f} s: "
            f"{c.distance_m:.3f} m, {c.height_m:+.3f} m, {c.rel_speed_m_s:.2f} m/s"
        )
    assert [n for k, n, _ in said if k == "state"][-1] == "done", said[-20:]
    assert code == 0, run.err()[-3000:]
    assert flown.delivered == 4, said
    assert not [d for k, n, d in said if k == "info" and n.startswith("bucket dropped")], said
    grabs = [c.point for c in flown.checks if c.action == "grab"]
    releases = [c.point for c in flown.checks if c.action == "release"]
    assert sorted(set(grabs)) == [1, 2, 3, 4] and sorted(set(releases)) == [5, 6, 7, 8]
    assert all(c.ok for c in flown.checks), [c for c in flown.checks if not c.ok]
