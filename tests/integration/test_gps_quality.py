"""The platform's GPS quality in the running demo (virtual clock, line course, 2 m/s): DGPS is
one alarm and no descent, however long it lasts, and the alarm clears once when RTK returns."""

from __future__ import annotations

import asyncio
import json
import sqlite3
from pathlib import Path

import pytest
from demo_helpers import names, run_virtual, wait_for

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from gcs.storage.db import open_database

pytestmark = pytest.mark.timeout(120)

DGPS_S = 150.0  # over twice the 60 s stall time


def test_dgps_is_one_alarm_episode_and_no_descent_then_one_clear(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'dgps.sqlite'}"
    engine = open_database(url)
    records: list[Record] = []
    seen: dict[str, int] = {}

    async def script(ctx: DemoContext) -> None:
        await asyncio.sleep(DGPS_S)
        seen["fixed_at"] = len(records)
        seen["snapshot_alarms"] = len(ctx.system.pilot.snapshot().alarms)
        ctx.system.set_platform_gps("rtk")
        pilot = ctx.system.pilot
        await wait_for(ctx, lambda: "descend" in names(records[seen["fixed_at"] :], "state"))
        seen["active_after"] = len(pilot.snapshot().alarms)

    until_descent = DemoRun(
        script=script, until=lambda c: "active_after" in seen, duration_s=DGPS_S + 200,
        engine=engine, db_url=url,
    )  # fmt: skip
    try:
        rep = run_virtual(DemoOptions(gps="dgps"), until_descent, records)
    finally:
        engine.dispose()
    during = records[: seen["fixed_at"]]
    assert [(r.kind, r.name, r.detail) for r in during if r.kind in ("alarm", "cleared")] == [
        ("alarm", "platform GPS degraded", "DGPS: no descent")
    ]
    assert names(during, "state") == ["preflight"]  # never off the ground, never a descent
    assert seen["snapshot_alarms"] == 1
    after = records[seen["fixed_at"] :]
    assert [r.name for r in after if r.kind == "cleared"].count("platform GPS degraded") == 1
    assert rep["alarm_episodes_by_name"]["platform GPS degraded"] == 1
    assert seen["active_after"] == 0
    with sqlite3.connect(tmp_path / "dgps.sqlite") as db:  # the recorder keeps both ends
        rows = db.execute(
            "select kind, detail from events where kind in ('mission.alarm', 'mission.cleared') "
            "order by t_s"
        ).fetchall()
    gps = [kind for kind, d in rows if json.loads(d)["name"] == "platform GPS degraded"]
    assert gps == ["mission.alarm", "mission.cleared"]


def test_rtk_float_flies_but_refuses_descents_with_one_alarm_saying_why() -> None:
    records: list[Record] = []
    rep = run_virtual(DemoOptions(gps="float"), DemoRun(duration_s=120.0), records)
    assert [(r.kind, r.name) for r in records if r.kind in ("alarm", "cleared")] == [
        ("alarm", "platform GPS degraded")
    ]
    assert "transit" in names(records, "state") and "descend" not in names(records, "state")
    assert rep["alarms_active"] == [
        "platform GPS degraded: RTK float: descents only while the predicted error is within 0.12 m"
    ]
    assert rep["waiting_for"].startswith("descent refused: platform GPS RTK float: predicted")
    assert rep["dropped"] == [] and rep["alarms"] == 1
