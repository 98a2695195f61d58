"""The platform link's latency, unknown to the configuration, estimated online (virtual clock).

The demo's platform radio holds every frame 100 ms that the mission's configuration does not
know of (it knows the baud and the platform's own 50 ms from fix to first byte). The mission
estimates the latency from STATUS's GPS time of week and the helicopter's SYSTEM_TIME, flies
with it, and delivers; without a GPS time at the station it says so once and flies with the
configured value.
"""

from __future__ import annotations

from pathlib import Path

from demo_helpers import run_virtual, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import PLATFORM_BAUD, DemoOptions
from gcs.storage.db import open_database
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.radio import RadioConfig

RADIO_LATENCY_S = 0.1
#: The truth: the platform's GPS output delay (the demo platform's) and the radio's.
TRUE_LATENCY_S = PlatformConfig().gps_latency_s + RADIO_LATENCY_S


def test_a_mission_with_100ms_of_unknown_latency_delivers_four_and_drops_none(
    tmp_path: Path,
) -> None:
    records: list[Record] = []
    status: list[str] = []

    async def status_line(ctx: DemoContext) -> None:
        assert ctx.recording is not None
        await wait_for(ctx, lambda: ctx.system.pilot.mission.guidance.latency_estimated, 60.0)
        status.append(ctx.recording.status_extra())

    radio = RadioConfig(baud=PLATFORM_BAUD, latency_s=RADIO_LATENCY_S)
    engine = open_database(str(tmp_path / "latency.sqlite"))
    try:
        run = DemoRun(duration_s=600, engine=engine, script=status_line)
        report = run_virtual(DemoOptions(radio=radio), run, records)
    finally:
        engine.dispose()
    assert report["buckets_delivered"] == 4 and report["dropped"] == []
    assert abs(report["latency_estimate_s"] - TRUE_LATENCY_S) <= 0.015
    estimated = [r for r in records if r.name == "latency estimated"]
    assert len(estimated) == 1 and estimated[0].time_s - records[0].time_s <= 30.0
    assert not [r for r in records if r.name == "latency not estimated"]
    assert status and status[0].startswith(" latency=0.1") and status[0].endswith("(estimated)")


def test_without_gps_time_at_the_station_one_warning_and_the_configured_latency() -> None:
    records: list[Record] = []

    async def no_system_time(ctx: DemoContext) -> None:
        # an autopilot that does not stream SYSTEM_TIME; the station's clock is not marked
        # synchronised (LinkTiming.station_clock_synced is False in the demo)
        streams = ctx.system.vehicle.streams
        streams.streamable = streams.streamable - {mavlink.MAVLINK_MSG_ID_SYSTEM_TIME}

    report = run_virtual(DemoOptions(), DemoRun(duration_s=90, script=no_system_time), records)
    warnings = [r for r in records if r.name == "latency not estimated"]
    assert len(warnings) == 1, [r.detail for r in warnings]
    assert "no GPS time at the station" in warnings[0].detail
    assert "configured 0.050 s" in warnings[0].detail
    assert report["latency_estimate_s"] is None
    assert not [r for r in records if r.name == "latency estimated"]
