"""The runtime closes MAVSDK on every way out: a clean close, and a link that cannot open
after MAVSDK found the helicopter (the simulator's px4 flavour, in-process, real time)."""

from __future__ import annotations

import argparse
import asyncio
import socket
from collections.abc import AsyncIterator
from pathlib import Path

import pytest

from bridge.backends.mavsdk_backend import MavsdkBackend
from bridge.config import config_from_args
from bridge.links import LinkOpenError
from gcs.commands import bridge
from gcs.runtime.core import build_runtime
from gcs.storage.db import open_database
from sim_vehicle.heli.runner import HeliRunner
from sim_vehicle.heli.vehicle import SimVehicle

pytestmark = pytest.mark.timeout(90)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
async def px4() -> AsyncIterator[int]:
    """A simulated px4 helicopter sending to a free port: MAVSDK's."""
    port = free_udp_port()
    heli = HeliRunner(SimVehicle("px4"))
    heli.vehicle.boot_s = asyncio.get_running_loop().time()
    await heli.open([f"udpout:127.0.0.1:{port}"])
    task = asyncio.create_task(heli.run())
    yield port
    task.cancel()
    await asyncio.gather(task, return_exceptions=True)
    await heli.close()


def mavsdk_runtime_args(platform_url: str, vehicle_port: int) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    bridge.add_arguments(p)
    return p.parse_args(["--platform", platform_url, "--vehicle", f"udp:127.0.0.1:{vehicle_port}",
                         "--backend", "mavsdk", "--mode", "offboard"])  # fmt: skip


@pytest.mark.parametrize("platform_busy", [False, True])
async def test_mavsdk_is_closed_on_every_way_out(
    tmp_path: Path, px4: int, platform_busy: bool
) -> None:
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind(("127.0.0.1", 0))
    url = f"udp:127.0.0.1:{busy.getsockname()[1]}" if platform_busy else "udp:127.0.0.1:0"
    engine = open_database(f"sqlite:///{tmp_path / 'run.sqlite'}")
    try:
        args = mavsdk_runtime_args(url, px4)
        rt = build_runtime(bridge.runtime_config(args, config_from_args(args)), engine)
        backend = rt.backend
        assert isinstance(backend, MavsdkBackend)
        assert sorted(rt.station.links) == ["platform"]  # MAVSDK opens the vehicle URL
        if platform_busy:
            with pytest.raises(LinkOpenError):
                await rt.start()
        else:
            async with rt:
                assert backend._mavsdk is not None  # connected: it found the helicopter
    finally:
        busy.close()
        engine.dispose()
    assert backend._mavsdk is None and backend._tasks == []
