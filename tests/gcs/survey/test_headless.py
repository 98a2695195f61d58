"""The guided survey without a screen, against the simulated platform on UDP (virtual clock):
the same workflow as the console's, in progress lines, saved and uploaded."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from platform_run import LossyPlatform, run_with_platform

from bridge.station.station import Station
from gcs.storage.db import open_database
from gcs.survey.headless import guided_survey
from gcs.survey.service import SurveyService
from sim_vehicle.platform import PlatformConfig

pytestmark = pytest.mark.timeout(120)


def guided(tmp_path: Path, gps: str) -> dict[str, Any]:
    engine = open_database(f"sqlite:///{tmp_path / 's.sqlite'}")
    seen: dict[str, Any] = {"lines": [], "asked": 0}

    async def ask(prompt: str) -> str | None:
        seen["asked"] += 1
        return "\n"  # the operator presses Enter at once

    async def body(station: Station, platform: LossyPlatform) -> None:
        sim = platform.runner.sim
        sim.set_motion(False)
        service = SurveyService(station, engine, "platform")
        service.start()
        seen["version"] = await guided_survey(
            service, ask, seen["lines"].append, duration_s=3.0, place_antenna=sim.set_antenna_on
        )
        await service.stop()
        seen["row"] = service.latest()
        seen["true"] = platform.offsets
        seen["platform_id"] = sim.controller.survey_id

    try:
        run_with_platform(body, config=PlatformConfig(seed=5, gps=gps))
    finally:
        engine.dispose()
    return seen


def test_guided_survey_headless_marks_saves_and_uploads(tmp_path: Path) -> None:
    seen = guided(tmp_path, "rtk")
    lines = seen["lines"]
    assert seen["asked"] == 9 and seen["version"] == 1
    assert sum(1 for ln in lines if ln.startswith("  averaging: 100 %")) == 9
    assert any(ln.startswith("point 8: spread ") for ln in lines)
    assert "survey 1 saved as version 1" in lines
    assert lines[-1] == "STATUS reports survey 1: the platform uses it."
    assert not [ln for ln in lines if "warning" in ln]
    row = seen["row"]
    assert row.version == 1 and row.ack_result == 0 and seen["platform_id"] == 1
    worst = max(math.hypot(f - tf, r - tr) for (f, r), (tf, tr) in
                zip(row.offsets, seen["true"], strict=True))  # fmt: skip
    assert worst < 0.05


def test_guided_survey_headless_warns_without_rtk(tmp_path: Path) -> None:
    lines = guided(tmp_path, "gps")["lines"]
    warnings = [ln for ln in lines if ln.startswith("  warning: ")]
    assert any("not RTK fixed" in ln for ln in warnings)
    assert any("spread" in ln and "over 3 cm" in ln for ln in warnings)
