"""pymavlink's mavutil drives the ardupilot flavour over UDP, as a script drives ArduCopter SITL."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from pymavlink import mavutil

SPEEDUP = "4"
FAST = (
    "--param",
    "SIM_GPS_DELAY=3",
    "--param",
    "H_RSC_RUNUP_TIME=4",
    "--param",
    "SIM_ARM_SETTLE=0",
)


def wait_for(m: Any, kind: str, cond: Callable[[Any], bool], timeout_s: float) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        gcs_heartbeat(m)
        msg = m.recv_match(type=kind, blocking=True, timeout=0.2)
        if msg is not None and cond(msg):
            return msg
    raise AssertionError(f"no {kind} as expected within {timeout_s} s")


def gcs_heartbeat(m: Any) -> None:
    """A ground station's heartbeat, at most every 0.2 s (the GCS failsafe watches for it)."""
    now = time.monotonic()
    if now - getattr(m, "_last_hb", 0.0) >= 0.2:
        m._last_hb = now
        m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                             0, 0, 0)  # fmt: skip


def command(m: Any, cmd: int, *p: float) -> Any:
    args = [*p, *[0.0] * (7 - len(p))]
    m.mav.command_long_send(m.target_system, m.target_component, cmd, 0, *args)
    return wait_for(m, "COMMAND_ACK", lambda a: a.command == cmd, 10)


def connect(port: int) -> Any:
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        gcs_heartbeat(m)
        if m.wait_heartbeat(timeout=1):
            return m
    raise AssertionError("no heartbeat from the simulator")


def test_guided_take_off_and_global_set_point(sim_heli: Any, udp_port: int) -> None:
    sim_heli("--mavlink", f"udp:127.0.0.1:{udp_port}", "--speedup", SPEEDUP, *FAST)
    m = connect(udp_port)
    assert m.messages["HEARTBEAT"].type == mavutil.mavlink.MAV_TYPE_HELICOPTER
    assert m.flightmode == "STABILIZE"
    # nothing streams until asked
    assert m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1.0) is None
    m.mav.request_data_stream_send(m.target_system, m.target_component,
                                   mavutil.mavlink.MAV_DATA_STREAM_ALL, 10, 1)  # fmt: skip
    wait_for(m, "GLOBAL_POSITION_INT", lambda g: True, 5)
    m.set_mode("GUIDED")
    wait_for(m, "HEARTBEAT", lambda h: m.flightmode == "GUIDED", 5)

    wait_for(m, "EKF_STATUS_REPORT", lambda e: e.flags & mavutil.mavlink.EKF_POS_HORIZ_ABS, 10)
    ack = command(m, mavutil.mavlink.MAV_CMD_DO_AUX_FUNCTION, 32, 2)
    assert ack.result == 0
    ack = command(m, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mavutil.mavlink.MAV_RESULT_FAILED  # interlock engaged: refused
    assert m.messages["STATUSTEXT"].text == "PreArm: Motor Interlock Enabled"
    command(m, mavutil.mavlink.MAV_CMD_DO_AUX_FUNCTION, 32, 0)
    assert command(m, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    command(m, mavutil.mavlink.MAV_CMD_DO_AUX_FUNCTION, 32, 2)
    assert command(m, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10).result == 0
    wait_for(m, "STATUSTEXT", lambda s: "run-up complete" in s.text, 20)
    assert m.messages["GLOBAL_POSITION_INT"].relative_alt < 100  # no climb before run-up
    top = wait_for(m, "GLOBAL_POSITION_INT", lambda g: g.relative_alt > 9500, 30)
    assert top.relative_alt < 11000

    home = m.messages["GLOBAL_POSITION_INT"]
    lat, lon = home.lat + 900, home.lon + 600  # about 10 m north, 5.6 m east
    for _ in range(3):
        m.mav.set_position_target_global_int_send(
            0, m.target_system, m.target_component,
            mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0b110111111000,
            lat, lon, 12.0, 0, 0, 0, 0, 0, 0, 0, 0,
        )  # fmt: skip

    def there(g: Any) -> bool:
        dn = (g.lat - lat) * 1e-7 * 111_320
        de = (g.lon - lon) * 1e-7 * 111_320 * math.cos(math.radians(g.lat * 1e-7))
        return math.hypot(dn, de) < 0.3 and abs(g.relative_alt - 12000) < 300

    wait_for(m, "GLOBAL_POSITION_INT", there, 40)
    m.close()
