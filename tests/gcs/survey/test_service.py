"""The survey service against the simulated platform on loopback UDP, on the virtual clock:
uploads re-sent until ACKed, stored outcomes, one sequence counter per platform link."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Coroutine
from pathlib import Path
from typing import Any

import pytest

from bridge import clock
from bridge.links import Link, make_link, parse_link_url
from bridge.station import LinkSpec, Station
from gcs.storage.db import open_database
from gcs.survey.service import SurveyService
from protocol import Decoder, Survey
from sim_vehicle.platform import PlatformConfig
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.radio import RadioConfig

pytestmark = pytest.mark.timeout(60)


class LossyPlatform:
    """The simulated platform as the demo runs it (a UDP link to the station's), whose radio
    loses the first ``lose`` SURVEY frames sent to it; every SURVEY heard is kept."""

    def __init__(self, lose: int = 0) -> None:
        self.runner = PlatformRunner([Port("gs", self._send, RadioConfig(baud=57600))],
                                     PlatformConfig(seed=5))  # fmt: skip
        self.lose = lose
        self.heard: list[Survey] = []  # every SURVEY that reached the platform's antenna
        self._decoder = Decoder()
        self._link: Link | None = None
        self._task: asyncio.Task[None] | None = None

    @property
    def offsets(self) -> tuple[tuple[float, float], ...]:
        return tuple(self.runner.sim.geometry.survey_offsets())

    async def start(self, station: Station) -> None:
        addr = station.links["platform"].local_address
        assert addr is not None
        self._link = make_link(parse_link_url(f"udpout:127.0.0.1:{addr[1]}"), name="sim")
        self._link.on_data = self._received
        await self._link.open()
        self._task = asyncio.get_running_loop().create_task(self.runner.run())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            await asyncio.gather(self._task, return_exceptions=True)
        if self._link is not None:
            await self._link.close()

    def _send(self, data: bytes) -> None:
        if self._link is not None:
            self._link.send(data)

    def _received(self, data: bytes, now: float) -> None:
        surveys = [m for m in self._decoder.feed(data) if isinstance(m, Survey)]
        self.heard += surveys
        if surveys and self.lose > 0:
            self.lose -= 1
            return
        self.runner.received(0, data, now)


Body = Callable[[Station, LossyPlatform], Coroutine[Any, Any, None]]


def run_with_platform(body: Body, lose: int = 0) -> None:
    async def main() -> None:
        station = Station([LinkSpec("platform", "udp:127.0.0.1:0", "platform")], silence_s=None)
        platform = LossyPlatform(lose)
        await station.start()
        await platform.start(station)
        try:
            await body(station, platform)
        finally:
            await platform.stop()
            await station.stop()

    clock.run(main(), speedup=None)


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


def test_the_station_refuses_send_platform_on_a_link_that_is_not_a_platform_link() -> None:
    station = Station([LinkSpec("heli", "udp:127.0.0.1:0", "vehicle")])
    with pytest.raises(ValueError, match="not a platform link"):
        station.send_platform("heli", Survey(1, ((0.0, 0.0),) * 8))
