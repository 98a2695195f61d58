"""The survey service against the simulated platform on loopback UDP, on the virtual clock:
uploads re-sent until ACKed, stored outcomes, one sequence counter per platform link."""

from __future__ import annotations

import asyncio
from pathlib import Path
from typing import Any

import pytest
from platform_run import LossyPlatform, run_with_platform

from bridge.station.station import Station
from gcs.storage.db import open_database
from gcs.survey.service import SurveyService
from protocol import Survey

pytestmark = pytest.mark.timeout(60)


def test_upload_is_resent_until_the_simulated_platform_acks_it_and_the_outcome_stored(
    tmp_path: Path,
) -> None:
    engine = open_database(f"sqlite:///{tmp_path / 's.sqlite'}")
    seen: dict[str, Any] = {}

    async def body(station: Station, platform: LossyPlatform) -> None:
        service = SurveyService(station, engine, "platform")
        saved = service.import_offsets(platform.offsets, "imported from test")
        service.start()
        up = service.upload(Survey(saved.survey_id, saved.offsets), version=saved.version)
        seen["accepted"] = await service.wait(up, timeout_s=30.0)
        seen["up"] = up
        await service.stop()
        seen["controller_id"] = platform.runner.sim.controller.survey_id
        seen["row"] = service.load(saved.version)
        seen["heard"] = list(platform.heard)

    try:
        run_with_platform(body, lose=2)
    finally:
        engine.dispose()
    up = seen["up"]
    assert seen["accepted"] is True and up.ack_result == 0
    assert up.tries == 3  # two lost on the way, the third ACKed, then no more
    assert [s.seq for s in seen["heard"]] == [0, 1, 2]
    assert seen["controller_id"] == 1  # the platform took the survey (id 1: the first saved)
    row = seen["row"]
    assert row.ack_result == 0 and row.uploaded_at_s is not None and row.ack_at_s is not None


def test_uploads_and_other_senders_share_the_links_one_sequence_counter() -> None:
    seen: dict[str, Any] = {}

    async def body(station: Station, platform: LossyPlatform) -> None:
        service = SurveyService(station, None, "platform", resend_s=0.5)
        service.start()
        guided = service.guided()  # the guided survey's upload, beside a plain one
        guided.offsets = platform.offsets
        assert guided.start_upload(station.now()) == []
        plain = service.upload(Survey(40, platform.offsets))
        for _ in range(3):  # a third sender: anything else on the link goes the same way
            await asyncio.sleep(0.3)
            assert station.send_platform("platform", Survey(99, platform.offsets)) is not None
        await service.wait(plain, timeout_s=30.0)
        while guided.ack_result is None:
            await asyncio.sleep(0.05)
        await service.stop()
        seen["heard"] = list(platform.heard)
        seen["answers"] = (plain.ack_result, guided.ack_result, guided.upload_tries, plain.tries)

    run_with_platform(body, lose=4)
    heard = seen["heard"]
    seqs = [s.seq for s in heard]
    assert seqs == list(range(len(heard))), seqs  # consecutive, whoever sent
    ids = [s.survey_id for s in heard]
    assert {40, 99, guided_id(ids)} <= set(ids)
    assert ids.index(99) < max(i for i, v in enumerate(ids) if v == 40)  # interleaved
    assert seen["answers"][:2] == (0, 0) and seen["answers"][2] >= 2 and seen["answers"][3] >= 2


def guided_id(ids: list[int]) -> int:
    """The guided survey's id: the one that is neither the plain upload's nor the third's."""
    (other,) = set(ids) - {40, 99}
    return other
