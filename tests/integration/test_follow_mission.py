"""The cargo mission flown in the autopilots' own follow modes, fed our FOLLOW_TARGET.

The pilot sends the guidance's set-points as FOLLOW_TARGET (bridge.follow) and switches the
simulated helicopter to ArduPilot FOLLOW or PX4 AUTO.FOLLOW_TARGET once at take-off height;
the whole demo runs on the virtual clock. ArduPilot uses every target with its timestamp and
delivers all four buckets; PX4 takes a target at most every 500 ms, so its hook trails the
points further (it may miss a release on a turn), which is why deckhand's own guidance is the
default.
"""

from __future__ import annotations

from typing import Any

import pytest
from demo_helpers import names, run_virtual

from bridge.mission import Record
from gcs.demo.run import DemoRun
from gcs.demo.system import DemoOptions

FOLLOW_MODE = {"ardupilot": "FOLLOW", "px4": "AUTO.FOLLOW_TARGET"}


def fly(flavor: str, beacon: bool = False) -> tuple[dict[str, Any], list[Record], Any]:
    records: list[Record] = []
    seen: dict[str, Any] = {}

    async def script(ctx: Any) -> None:
        seen["pilot"] = ctx.system.pilot
        seen["vehicle"] = ctx.system.vehicle

    options = DemoOptions(flavor=flavor, control="follow", follow_beacon=beacon)
    report = run_virtual(options, DemoRun(duration_s=600, script=script), records)
    return report, records, seen


@pytest.mark.slow  # a whole mission
@pytest.mark.timeout(120)
def test_ardupilot_follow_mode_delivers_four_buckets() -> None:
    report, records, seen = fly("ardupilot", beacon=True)
    assert report["buckets_delivered"] == 4, report
    assert report["phase"] == "done"
    entered = [r for r in records if r.name == "transit" and "mode FOLLOW" in r.detail]
    assert entered, names(records, "state")
    sent = seen["pilot"].sent
    assert sent.get("FOLLOW_TARGET", 0) > 1000 and sent.get("GLOBAL_POSITION_INT", 0) > 1000
    assert "SET_POSITION_TARGET_GLOBAL_INT" not in sent
    params = seen["vehicle"].params
    assert params["FOLL_SYSID"] == 255.0 and params["FOLL_OFS_X"] == 0.0
    assert report["tracking_error_m"]["rms"] < 0.15
    print(f"\nardupilot FOLLOW: {report['tracking_error_m']}")


@pytest.mark.slow  # a whole mission
@pytest.mark.timeout(120)
def test_px4_follow_target_mode_tracks_the_task_points() -> None:
    report, records, seen = fly("px4")
    assert report["phase"] == "done", report
    entered = [r for r in records if r.name == "transit" and FOLLOW_MODE["px4"] in r.detail]
    assert entered, names(records, "state")
    sent = seen["pilot"].sent
    assert sent.get("FOLLOW_TARGET", 0) > 1000 and "SET_POSITION_TARGET_GLOBAL_INT" not in sent
    assert sent.get("PARAM_SET", 0) >= 3  # FLW_TGT_DST, FLW_TGT_FA, and FLW_TGT_HT as it changes
    assert seen["vehicle"].params["FLW_TGT_DST"] == 1.0  # PX4_MIN_DISTANCE_M
    assert names(records, "state").count("grab") >= 4  # every grab point was reached
    assert report["buckets_delivered"] >= 1
    err = report["tracking_error_m"]
    assert 0.05 < err["rms"] < 0.5  # followed, but PX4's throttled fusion trails the points
    print(f"\npx4 FOLLOW_TARGET: {err}, delivered {report['buckets_delivered']}")
