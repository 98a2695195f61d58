"""One runtime for ``log``, ``bridge``, ``console`` and ``demo``: built from what each front end
parses, the same object graph where it should be, and nothing left open once it is closed.

Real loopback sockets and a real SQLite file; the demo's simulators really start."""

from __future__ import annotations

import argparse
import asyncio
import os
import socket
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest
from sqlalchemy import Engine

from bridge.config import config_from_args
from bridge.pilot.pilot import Pilot
from bridge.station.station import Station
from gcs.commands import bridge, console, demo, log
from gcs.demo.system import DemoSystem
from gcs.runtime.core import Runtime, RuntimeConfigError, build_runtime
from gcs.runtime.recording import MissionRecording
from gcs.storage.db import open_database
from gcs.survey.service import SurveyService

pytestmark = pytest.mark.timeout(120)
LINKS = ("--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0")


def parse(command: ModuleType, *argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    command.add_arguments(p)
    return p.parse_args(list(argv))


def production(command: ModuleType, *argv: str) -> Callable[[Engine], Runtime]:
    """How the command builds its runtime from its command line."""
    args = parse(command, *argv)

    def build(engine: Engine) -> Runtime:
        return build_runtime(command.runtime_config(args, config_from_args(args)), engine)

    return build


class Demo:
    """The demo's runtime, with its simulators started and stopped around it."""

    def __init__(self, engine: Engine) -> None:
        args = parse(demo, "--headless")
        self.system = DemoSystem(demo.demo_options(args, 0.0), engine)
        self.runtime = self.system.runtime


def open_fds() -> set[str]:
    return set(os.listdir("/proc/self/fd"))


async def left_open(before: set[str]) -> dict[str, str]:
    """File descriptors opened since ``before`` and still open once the loop has run the
    transports' deferred closes (a few turns, no time)."""
    for _ in range(10):
        new = open_fds() - before
        if not new:
            break
        await asyncio.sleep(0)
    return {fd: os.readlink(f"/proc/self/fd/{fd}") for fd in open_fds() - before}


async def built_started_and_closed(
    tmp_path: Path, make: Callable[[Engine], Runtime | Demo]
) -> tuple[Runtime, dict[str, str]]:
    """Build, start and close the runtime; what it left open (file descriptors)."""
    mine = asyncio.current_task()
    before = open_fds()
    engine = open_database(f"sqlite:///{tmp_path / 'run.sqlite'}")
    made = make(engine)
    if isinstance(made, Demo):
        rt = made.runtime
        await made.system.start()
        assert all(rt.station.links[n].is_up for n in ("platform", "vehicle"))
        await made.system.stop()
    else:
        rt = made
        async with rt:
            assert all(link.is_up for link in rt.station.links.values())
            if rt.pilot is not None:
                rt.start_pilot()
            await asyncio.sleep(0.05)
    engine.dispose()
    assert [t for t in asyncio.all_tasks() if t is not mine and not t.done()] == []
    assert not any(link.is_up for link in rt.station.links.values())
    return rt, await left_open(before)


FRONT_ENDS: dict[str, Callable[[], Callable[[Engine], Runtime | Demo]]] = {
    "log": lambda: production(log, *LINKS),
    "bridge": lambda: production(bridge, *LINKS),
    "console": lambda: production(console, *LINKS),
    "demo": lambda: Demo,
}


@pytest.mark.parametrize("name", tuple(FRONT_ENDS))
async def test_each_front_end_builds_the_one_runtime_and_closing_leaves_nothing_open(
    tmp_path: Path, name: str
) -> None:
    rt, still_open = await built_started_and_closed(tmp_path, FRONT_ENDS[name]())
    assert still_open == {}
    assert type(rt.station) is Station
    assert type(rt.recording) is MissionRecording
    assert rt.recording.station is rt.station  # one station, recorded once
    assert rt.recording.recorder.session_closed
    assert sorted(rt.station.links) == ["platform", "vehicle"]
    assert rt.backend is None
    if name == "log":
        assert rt.pilot is None and rt.survey is None
    else:
        assert type(rt.pilot) is Pilot
        assert rt.pilot.station is rt.station
        assert type(rt.survey) is SurveyService and rt.survey.station is rt.station
        assert rt.recording.on_record in rt.pilot._listeners  # the mission's events recorded


async def test_the_four_graphs_have_the_same_classes(tmp_path: Path) -> None:
    shapes = []
    for name, make in FRONT_ENDS.items():
        (tmp_path / name).mkdir()
        rt, _ = await built_started_and_closed(tmp_path / name, make())
        shapes.append(
            (type(rt.station), type(rt.recording), type(rt.pilot) if name != "log" else Pilot)
        )
    assert len(set(shapes)) == 1


async def test_a_link_that_cannot_open_closes_what_the_runtime_opened(tmp_path: Path) -> None:
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind(("127.0.0.1", 0))
    port = busy.getsockname()[1]
    from bridge.links import LinkOpenError

    try:
        make = production(bridge, "--platform", "udp:127.0.0.1:0",
                          "--vehicle", f"udp:127.0.0.1:{port}")  # fmt: skip
        before = open_fds()
        engine = open_database(f"sqlite:///{tmp_path / 'run.sqlite'}")
        rt = make(engine)
        with pytest.raises(LinkOpenError):
            await rt.start()
        engine.dispose()
        assert await left_open(before) == {}
        assert not any(link.is_up for link in rt.station.links.values())
    finally:
        busy.close()


def test_a_pilot_without_its_links_is_a_runtime_configuration_error() -> None:
    args = parse(bridge, "--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0")
    rc = bridge.runtime_config(args, config_from_args(args))
    from dataclasses import replace

    assert rc.pilot is not None
    lone = replace(rc, links=rc.links[:1])
    with pytest.raises(RuntimeConfigError, match="vehicle link"):
        build_runtime(lone)


@pytest.mark.parametrize("command", [bridge, console])
def test_the_mission_and_the_station_lose_the_vehicle_at_the_same_heartbeat_timeout(
    command: ModuleType, tmp_path: Path
) -> None:
    toml = tmp_path / "deckhand.toml"
    toml.write_text("[station]\nheartbeat_timeout_s = 5.5\n")
    args = parse(command, *LINKS, "--config", str(toml))
    rc = command.runtime_config(args, config_from_args(args))
    assert rc.station.heartbeat_timeout_s == 5.5
    assert rc.pilot is not None and rc.pilot.mission.heartbeat_timeout_s == 5.5
