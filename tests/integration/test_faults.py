"""Faults in a running demo (virtual clock): the platform link cut short and long, a spoofed
TARGETS frame, the platform's GPS degraded to plain GPS mid-mission."""

from __future__ import annotations

import asyncio
import math

import pytest
from demo_helpers import names, phase_is, run_virtual, wait_for

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from protocol.geodesy import local_offset

pytestmark = pytest.mark.timeout(90)


def grabbed(records: list[Record]) -> bool:
    return "grab ok" in names(records, "info")


def test_link_cut_mid_descent_climbs_then_resumes() -> None:
    records: list[Record] = []
    seen: dict[str, float] = {}

    async def script(ctx: DemoContext) -> None:
        mission, system = ctx.system.pilot.mission, ctx.system
        await wait_for(ctx, phase_is(ctx, "descend"))
        await wait_for(ctx, lambda: mission.hook_cmd_m < 2.5)  # well into the descent
        seen["cut_hook"] = mission.hook_cmd_m
        seen["cut_at"] = len(records)
        system.cut_platform_link()
        await asyncio.sleep(2.0)  # past the 0.5 s staleness, short of the 5 s for "missing"
        seen["restore_hook"] = mission.hook_cmd_m
        seen["restore_at"] = len(records)
        system.cut_platform_link(False)

    run_virtual(DemoOptions(), DemoRun(script=script, until=lambda c: grabbed(records)), records)
    during = records[int(seen["cut_at"]) : int(seen["restore_at"])]
    assert "targets stale" in names(during, "alarm")
    assert "align" in names(during, "state")  # left the descent at once
    assert "grab" not in names(during, "state")
    assert "targets missing" not in names(records, "alarm")
    assert seen["restore_hook"] > seen["cut_hook"] + 0.5  # climbed to safety
    after = records[int(seen["restore_at"]) :]
    assert "targets fresh again" in names(after, "info")
    assert names(after, "state").count("descend") >= 1 and grabbed(after)


@pytest.mark.parametrize(("action", "phase"), [("hold", "hold"), ("land", "landing")])
def test_long_link_cut_takes_the_configured_action(action: str, phase: str) -> None:
    records: list[Record] = []

    async def script(ctx: DemoContext) -> None:
        await wait_for(ctx, phase_is(ctx, "align", "descend"))
        ctx.system.cut_platform_link()

    report = run_virtual(
        DemoOptions(missing_action=action),  # type: ignore[arg-type]
        DemoRun(script=script, until=lambda c: c.system.pilot.mission.phase.value == phase),
        records,
    )
    assert report["ended"] == "until"
    alarms = names(records, "alarm")
    assert alarms.index("targets stale") < alarms.index("targets missing")
    missing = next(r for r in records if r.name == "targets missing")
    stale = next(r for r in records if r.name == "targets stale")
    assert 4.0 < missing.time_s - stale.time_s < 5.5
    assert action in missing.detail
    assert names(records, "state")[-1] == phase


def test_spoofed_jump_is_rejected_and_the_mission_carries_on() -> None:
    records: list[Record] = []
    seen: dict[str, float] = {}

    async def script(ctx: DemoContext) -> None:
        pilot, system = ctx.system.pilot, ctx.system
        await wait_for(ctx, phase_is(ctx, "align"))
        system.spoof_targets(north_m=300.0, seq=200)
        await wait_for(ctx, lambda: "target jump" in names(records, "alarm"))
        worst = 0.0
        for _ in range(20):  # one second of set-points after the spoof
            await asyncio.sleep(0.05)
            sp, leg = pilot.setpoint, pilot.mission.leg
            assert sp is not None and leg is not None
            lat, lon = system.platform.sim.point_positions()[leg.point - 1]
            worst = max(worst, math.hypot(*local_offset(lat, lon, sp.lat_deg, sp.lon_deg)))
        seen["worst_m"] = worst

    run_virtual(DemoOptions(), DemoRun(script=script, until=lambda c: grabbed(records)), records)
    assert names(records, "alarm").count("target jump") == 1
    assert seen["worst_m"] < 3.0  # the set-point stayed with the true point, not 300 m off
    assert grabbed(records)


def test_gps_degraded_mid_mission_stops_the_descent_until_it_recovers() -> None:
    records: list[Record] = []
    seen: dict[str, int] = {}

    async def script(ctx: DemoContext) -> None:
        system = ctx.system
        await wait_for(ctx, phase_is(ctx, "align"))
        system.set_platform_gps("gps")
        seen["degraded_at"] = len(records)
        await asyncio.sleep(20.0)
        seen["recovered_at"] = len(records)
        system.set_platform_gps("rtk")

    run_virtual(DemoOptions(), DemoRun(script=script, until=lambda c: grabbed(records)), records)
    during = records[seen["degraded_at"] : seen["recovered_at"]]
    assert "platform GPS degraded" in names(during, "alarm")
    assert "descend" not in names(during, "state") and "grab" not in names(during, "state")
    after = records[seen["recovered_at"] :]
    assert "platform GPS recovered" in names(after, "info")
    assert "descend" in names(after, "state") and grabbed(after)
