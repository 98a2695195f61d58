"""The autopilots' own follow modes fed by ``bridge.follow``, on the simulator's virtual clock.

The simulated helicopter (sans-IO, stepped in a loop) flies ArduPilot FOLLOW or PX4
AUTO.FOLLOW_TARGET after the encoder's parameter set-up; the target is a point going round a
circle at 2 m/s, as a bucket point does when the platform turns. PX4 uses a target at most
every 500 ms, ArduPilot each one with its timestamp: PX4's error must come out larger.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.follow import FOLLOW_CAPS, PX4_MIN_DISTANCE_M, FollowConfig, FollowEncoder
from bridge.guidance.setpoint import SetPoint
from protocol.geodesy import flat_earth_point
from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink
HOME = (32.0356, 118.8146, 10.0)
DT = 1.0 / 200.0
CENTRE_N, RADIUS_M, SPEED_M_S, HEIGHT_M = 15.0, 8.0, 2.0, 10.0
FAST = {
    "ardupilot": {
        "SIM_GPS_DELAY": 1.0,
        "H_RSC_RUNUP_TIME": 2.0,
        "SIM_INTERLOCK_BOOT": 0.0,
        "SIM_ARM_SETTLE": 0.0,
    },
    "px4": {"SIM_GPS_DELAY": 1.0, "COM_SPOOLUP_TIME": 2.0},
}


def circle(t: float) -> tuple[float, float, float, float]:
    """(north, east, v_north, v_east) of the moving point at time ``t``."""
    w = SPEED_M_S / RADIUS_M
    a = w * t
    return (CENTRE_N + RADIUS_M * math.cos(a), RADIUS_M * math.sin(a),
            -SPEED_M_S * math.sin(a), SPEED_M_S * math.cos(a))  # fmt: skip


def setpoint(t: float) -> SetPoint:
    n, e, vn, ve = circle(t)
    lat, lon = flat_earth_point(HOME[0], HOME[1], n, e)
    yaw = math.degrees(math.atan2(ve, vn)) % 360.0
    return SetPoint(t, lat, lon, HOME[2] + HEIGHT_M, vn, ve, 0.0, yaw)


class Ground:
    """Our side of the link: a MAVLink object, the virtual clock, the vehicle stepped."""

    def __init__(self, flavor: str) -> None:
        self.v = SimVehicle(flavor, HOME, params=FAST[flavor])
        self.mav = M.MAVLink(None, 255, 190)
        self.now, self.k = 0.0, 0

    def send(self, *msgs: Any) -> list[Any]:
        data = b"".join(m.pack(self.mav) for m in msgs)
        return self.mav.parse_buffer(self.v.feed(data, self.now)) or []

    def command(self, cmd: int, *p: float) -> int:
        args = [*p, *[0.0] * (7 - len(p))]
        acks = [m for m in self.send(self.mav.command_long_encode(1, 1, cmd, 0, *args))
                if m.get_type() == "COMMAND_ACK"]  # fmt: skip
        return int(acks[0].result) if acks else -1

    def step(self) -> None:
        self.now += DT
        self.k += 1
        self.v.step(self.now, DT)
        if self.k % 4 == 0:
            self.v.tick(self.now)
        if self.k % 200 == 0:
            self.send(self.mav.heartbeat_encode(M.MAV_TYPE_GCS, 8, 0, 0, 0))

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / DT)):
            self.step()


def airborne(flavor: str) -> Ground:
    g = Ground(flavor)
    g.run(1.5)
    if flavor == "ardupilot":
        assert g.command(M.MAV_CMD_DO_SET_MODE, 1, 4) == 0
        assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
        assert g.command(M.MAV_CMD_DO_AUX_FUNCTION, 32, 2) == 0
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, HEIGHT_M) == 0
    else:
        assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
        alt = HOME[2] + HEIGHT_M
        assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt) == 0
    g.run(12.0)
    assert abs(g.v.flight.dyn.u - HEIGHT_M) < 0.3
    return g


def follow(flavor: str, seconds: float = 50.0, beacon: bool = False) -> tuple[float, float, float]:
    """(start distance, rms and max distance over the last 20 s) from the moving point.

    ``beacon``: the target reaches the vehicle only as GLOBAL_POSITION_INT.
    """
    g = airborne(flavor)
    enc = FollowEncoder(g.mav, FollowConfig(flavor, HOME[2], beacon=beacon))  # type: ignore[arg-type]
    g.send(*enc.setup(1))
    if flavor == "ardupilot":
        assert g.v.params["FOLL_SYSID"] == 255.0
        mode: tuple[int, ...] = (1, 23)
    else:
        assert g.v.params["FLW_TGT_DST"] == PX4_MIN_DISTANCE_M  # 0: PX4 does not control
        mode = (1, 4, 8)
    keep = "GLOBAL_POSITION_INT" if beacon else "FOLLOW_TARGET"

    def feed() -> None:
        g.send(*[m for m in enc.messages(setpoint(g.now)) if m.get_type() in (keep, "PARAM_SET")])

    feed()
    assert g.command(M.MAV_CMD_DO_SET_MODE, *mode) == 0
    assert g.v.flight.behaviour == "follow"
    d = g.v.flight.dyn
    n0, e0, _, _ = circle(g.now)
    start = math.hypot(d.n - n0, d.e - e0)
    errors: list[float] = []
    for i in range(round(seconds / DT)):
        if i % 10 == 0:  # 20 Hz, the platform's fix rate
            feed()
        g.step()
        if g.now > seconds - 20.0 + 13.5:
            n, e, _, _ = circle(g.now)
            errors.append(math.hypot(d.n - n, d.e - e))
    assert abs(d.u - HEIGHT_M) < 0.5
    rms = math.sqrt(sum(x * x for x in errors) / len(errors))
    return start, rms, max(errors)


def test_follow_target_message_fields() -> None:
    mav = M.MAVLink(None, 255, 190)
    enc = FollowEncoder(mav, FollowConfig("ardupilot", HOME[2], beacon=True), boot_time_s=2.0)
    sp = setpoint(3.5)
    ft, beacon = enc.messages(sp)
    assert ft.get_type() == "FOLLOW_TARGET" and beacon.get_type() == "GLOBAL_POSITION_INT"
    assert ft.timestamp == 1500 and ft.est_capabilities == FOLLOW_CAPS
    # 1 m under the set-point, where FOLL_OFS_Z -1 puts the helicopter back on it
    assert ft.lat == round(sp.lat_deg * 1e7) and ft.alt == pytest.approx(sp.alt_m - 1.0)
    assert list(ft.vel) == pytest.approx([sp.v_north_m_s, sp.v_east_m_s, 0.0])
    assert sum(q * q for q in ft.attitude_q) == pytest.approx(1.0)
    assert beacon.relative_alt == round((HEIGHT_M - 1.0) * 1000) and beacon.vx == round(
        sp.v_north_m_s * 100
    )
    px4 = FollowEncoder(mav, FollowConfig("px4", HOME[2]))
    first = px4.messages(sp)
    assert [m.get_type() for m in first] == ["PARAM_SET", "FOLLOW_TARGET"]
    assert first[0].param_value == pytest.approx(HEIGHT_M)
    assert [m.get_type() for m in px4.messages(setpoint(3.55))] == ["FOLLOW_TARGET"]


def test_px4_distance_shifts_the_target_ahead() -> None:
    mav = M.MAVLink(None, 255, 190)
    enc = FollowEncoder(mav, FollowConfig("px4", HOME[2], px4_distance_m=1.0))
    sp = setpoint(0.0)  # moving east at 2 m/s
    (ft,) = [m for m in enc.messages(sp) if m.get_type() == "FOLLOW_TARGET"]
    lat, lon = flat_earth_point(sp.lat_deg, sp.lon_deg, 0.0, 1.0)
    assert ft.lon == round(lon * 1e7) and ft.lat == round(lat * 1e7)


def test_follow_modes_follow_and_px4_throttling_shows() -> None:
    ap_start, ap_rms, ap_max = follow("ardupilot")
    px_start, px_rms, px_max = follow("px4")
    print(f"\nfollow rms/max m: ardupilot {ap_rms:.3f}/{ap_max:.3f}, px4 {px_rms:.3f}/{px_max:.3f}")
    assert ap_start > 5.0 and px_start > 5.0  # it had to get there
    assert ap_max < 0.5 and px_max < 1.0  # within each mode's accuracy
    assert px_rms > 1.2 * ap_rms  # 500 ms throttling against timestamped use (0.52 vs 0.36)


def test_ardupilot_follows_the_beacon_alone() -> None:
    g_start, _rms, worst = follow("ardupilot", seconds=40.0, beacon=True)
    assert g_start > 5.0 and worst < 0.5


def test_px4_follow_distance_is_at_least_1_m_and_0_flies_no_target() -> None:
    """Asked for 0, the encoder writes FLW_TGT_DST 1 (PX4's minimum), and FLW_TGT_RS 0.1 (its
    most responsive). PX4 itself takes 0 over
    MAVLink and then has a NaN orbit and no position control (measured on PX4 SITL); the px4
    flavour, given 0 directly, flies no target either and holds."""
    g = airborne("px4")
    enc = FollowEncoder(g.mav, FollowConfig("px4", HOME[2], px4_distance_m=0.0))
    g.v.params.set("FLW_TGT_RS", 0.5)  # set on the vehicle for a phone's GPS, say
    g.send(*enc.setup(1))
    assert g.v.params["FLW_TGT_DST"] == PX4_MIN_DISTANCE_M
    assert g.v.params["FLW_TGT_RS"] == pytest.approx(0.1)  # PX4's most responsive
    g.v.params.set("FLW_TGT_DST", 0.0)
    g.send(*enc.messages(setpoint(g.now)))
    assert g.command(M.MAV_CMD_DO_SET_MODE, 1, 4, 8) == 0
    d = g.v.flight.dyn
    n0, e0 = d.n, d.e
    for i in range(round(15.0 / DT)):
        if i % 10 == 0:
            g.send(*enc.messages(setpoint(g.now)))
        g.step()
    n, e, _, _ = circle(g.now)
    assert math.hypot(d.n - n0, d.e - e0) < 0.5 and math.hypot(d.n - n, d.e - e) > 5.0
