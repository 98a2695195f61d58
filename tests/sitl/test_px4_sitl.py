"""The PX4 SITL fixture itself: the vehicle on its offboard link, SIH's truth at home, cleanup."""

from __future__ import annotations

import socket
import time
from pathlib import Path
from typing import Any

import pytest
from px4_sitl import Px4Sitl, instance_free, platform_takeoff_point, px4_sitl_dir
from pymavlink.dialects.v20 import development as dialect

from protocol.geodesy import flat_earth_offset

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(120)]


def px4_heartbeat(port: int, timeout_s: float) -> Any:
    """The first autopilot HEARTBEAT heard on a UDP listener at ``port``."""
    mav = dialect.MAVLink(None)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", port))
        s.settimeout(0.5)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                data = s.recv(65536)
            except TimeoutError:
                continue
            for msg in mav.parse_buffer(data) or []:
                if msg.get_type() == "HEARTBEAT" and msg.autopilot == dialect.MAV_AUTOPILOT_PX4:
                    return msg
    return None


def test_px4_is_reached_on_its_offboard_link_at_the_platforms_take_off_point(
    px4: Px4Sitl,
) -> None:
    hb = px4_heartbeat(px4.offboard_port, 30)
    assert hb is not None, px4.log()[-2000:]
    assert hb.get_srcSystem() == px4.sysid
    assert px4.truth is not None
    deadline = time.monotonic() + 10
    while px4.truth.latest is None and time.monotonic() < deadline:
        time.sleep(0.1)
    truth = px4.truth.latest
    assert truth is not None, "no HIL_STATE_QUATERNION on the ground-truth port"
    lat, lon, alt = platform_takeoff_point()
    north, east = flat_earth_offset(lat, lon, truth.lat_deg, truth.lon_deg)
    assert abs(north) < 1.0 and abs(east) < 1.0 and abs(truth.alt_m - alt) < 1.0, truth


def test_a_stopped_instance_leaves_its_ports_and_files_free(tmp_path: Path) -> None:
    package = px4_sitl_dir()
    if package is None:
        pytest.skip("no PX4 SITL package")
    sitl = Px4Sitl(package, tmp_path)
    sitl.start(platform_takeoff_point())
    try:
        deadline = time.monotonic() + 20
        while not Path(f"/tmp/px4_lock-{sitl.instance}").exists():
            assert time.monotonic() < deadline, sitl.log()[-2000:]
            time.sleep(0.1)
    finally:
        sitl.stop()
    assert sitl.proc is not None and sitl.proc.poll() is not None
    assert instance_free(sitl.instance)
