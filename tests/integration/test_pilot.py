"""The pilot's own duties on the live demo: the GCS heartbeat, operator actions, the survey."""

from __future__ import annotations

import asyncio

import pytest
from demo_helpers import names, run_virtual, wait_for

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions

pytestmark = pytest.mark.timeout(60)


def test_heartbeat_actions_and_survey_upload() -> None:
    records: list[Record] = []
    seen: dict[str, object] = {}

    async def script(ctx: DemoContext) -> None:
        pilot = ctx.system.pilot
        start = pilot.sent.get("HEARTBEAT", 0)
        await asyncio.sleep(10.0)
        seen["heartbeats"] = pilot.sent.get("HEARTBEAT", 0) - start
        seen["pause"] = pilot.act("mission.pause")
        seen["bogus"] = pilot.act("mission.fly-to-the-moon")
        longs = pilot.sent.get("COMMAND_LONG", 0)
        seen["arm"] = pilot.act("vehicle.arm")
        seen["arm_sent"] = pilot.sent.get("COMMAND_LONG", 0) - longs
        seen["on_platform"] = pilot.survey_on_platform()
        seen["start"] = pilot.act("mission.start")
        await wait_for(ctx, lambda: pilot.mission.phase.value == "set_guided", 60)
        seen["snapshot"] = pilot.snapshot()

    run_virtual(
        DemoOptions(),
        DemoRun(autostart=False, script=script, until=lambda c: "snapshot" in seen),
        records,
    )
    assert 9 <= seen["heartbeats"] <= 11  # type: ignore[operator]
    assert seen["pause"] == "pause ignored: mission idle"
    assert "unknown action" in str(seen["bogus"])
    assert seen["arm"] == "arm: in idle" and seen["arm_sent"] == 1
    assert seen["on_platform"] is True  # uploaded while idle, before the mission was started
    assert "survey upload" in names(records, "info")
    assert str(seen["start"]).startswith("preflight")
    assert names(records, "operator") == ["pause", "arm", "start"]
    snap = seen["snapshot"]
    assert snap.phase == "set_guided" and snap.bucket == 1  # type: ignore[attr-defined]
    assert snap.buckets == ("waiting",) * 4 and not snap.finished  # type: ignore[attr-defined]
