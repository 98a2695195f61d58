"""The vehicle sans-IO on the virtual clock: signing, cargo, set-point rules, parameters."""

from __future__ import annotations

import math
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geodesy import flat_earth_point
from sim_vehicle.deck import StaticDeck
from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink
DT = 1.0 / 250.0
HOME = (32.0356, 118.8146, 10.0)
#: Booting with the interlock low and no accelerometer settling: these tests arm at once.
OLD_BOOT = {"SIM_INTERLOCK_BOOT": 0.0, "SIM_ARM_SETTLE": 0.0}
FAST = {"SIM_GPS_DELAY": 1.0, "H_RSC_RUNUP_TIME": 2.0, **OLD_BOOT}
FAST_PX4 = {"SIM_GPS_DELAY": 1.0, "COM_SPOOLUP_TIME": 2.0}


class Gcs:
    """A ground station's MAVLink object talking to one vehicle, with a virtual clock."""

    def __init__(self, v: SimVehicle, key: bytes | None = None, sysid: int = 255) -> None:
        self.v, self.now, self.k = v, 0.0, 0
        self.mav = M.MAVLink(None, sysid, 190)
        self.mav.robust_parsing = True  # a bad signature is BAD_DATA, not an exception
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.timestamp = 1000
            self.mav.signing.allow_unsigned_callback = lambda _m, _i: False
        self.got: list[Any] = []

    def _take(self, data: bytes) -> list[Any]:
        msgs = [m for m in self.mav.parse_buffer(data) or [] if m.get_type() != "BAD_DATA"]
        self.got.extend(msgs)
        return msgs

    def send(self, msg: Any) -> list[Any]:
        return self._take(self.v.feed(msg.pack(self.mav), self.now))

    def command(self, cmd: int, *p: float) -> Any:
        acks = self.acks(cmd, *p)
        return acks[0] if acks else None

    def acks(self, cmd: int, *p: float) -> list[Any]:
        args = [*p, *[0.0] * (7 - len(p))]
        return [m for m in self.send(self.mav.command_long_encode(1, 1, cmd, 0, *args))
                if m.get_type() == "COMMAND_ACK"]  # fmt: skip

    def stream(self, msg: Any, times: int, period_s: float = 0.1) -> None:
        """Send ``msg`` ``times`` times, ``period_s`` apart (a set-point stream)."""
        for _ in range(times):
            self.send(msg)
            self.run(period_s)

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / DT)):
            self.now += DT
            self.v.step(self.now, DT)
            self.k += 1
            if self.k % 5 == 0:
                if self.k % 125 == 0:
                    self.send(self.mav.heartbeat_encode(M.MAV_TYPE_GCS, 8, 0, 0, 0))
                self._take(self.v.tick(self.now))

    def texts(self) -> list[str]:
        return [m.text for m in self.got if m.get_type() == "STATUSTEXT"]


def flying(flavor: str = "ardupilot", deck: StaticDeck | None = None, up_m: float = 10.0) -> Gcs:
    v = SimVehicle(flavor, HOME, deck=deck, params=FAST if flavor == "ardupilot" else FAST_PX4)
    g = Gcs(v)
    g.run(1.5)
    if flavor == "ardupilot":
        g.command(M.MAV_CMD_DO_SET_MODE, 1, 4)
        assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        g.command(M.MAV_CMD_DO_AUX_FUNCTION, 32, 2)
    else:
        assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    alt = HOME[2] + up_m if flavor == "px4" else up_m  # PX4 takes AMSL, ArduPilot relative
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt).result == 0
    g.run(15.0)
    assert abs(v.flight.dyn.u - up_m) < 0.2
    return g


# --- signing ---------------------------------------------------------------------------------


def test_signed_commands_work_unsigned_and_wrong_key_refused() -> None:
    key, other = bytes(range(32)), bytes(32)
    v = SimVehicle("ardupilot", HOME, params=FAST, signing_key=key, signing_timestamp=10)
    good, none, wrong = Gcs(v, key), Gcs(v), Gcs(v, other, sysid=254)
    good.run(1.5)
    ack = good.command(M.MAV_CMD_DO_SET_MODE, 1, 4)
    assert ack is not None and ack.result == 0 and v.mode_name == "GUIDED"
    assert none.command(M.MAV_CMD_DO_SET_MODE, 1, 5) is None
    assert wrong.command(M.MAV_CMD_DO_SET_MODE, 1, 5) is None
    assert v.mode_name == "GUIDED" and v.rejected == 2
    # and what the vehicle sends is signed: a receiver with the key accepts it
    assert any(m.get_type() == "HEARTBEAT" for m in good._take(v.tick(good.now + 2)))
    assert wrong._take(v.tick(good.now + 4)) == []


# --- ardupilot rules -------------------------------------------------------------------------


def test_ardupilot_refuses_to_arm_before_gps_and_disarms_without_interlock() -> None:
    v = SimVehicle("ardupilot", HOME, params={"SIM_GPS_DELAY": 5.0, **OLD_BOOT})
    g = Gcs(v)
    ack = g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == M.MAV_RESULT_FAILED and ack.result_param2 == 1
    assert g.texts()[-1].startswith("PreArm: ")
    g.run(5.5)
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    g.run(9.0)
    assert v.flight.armed
    g.run(2.0)
    assert not v.flight.armed  # 10 s without the interlock
    assert any("interlock" in t for t in g.texts())


def test_interlock_by_rc8_override_lapses_after_3_s() -> None:
    v = SimVehicle("ardupilot", HOME, params=FAST)
    g = Gcs(v)
    g.run(1.5)
    g.send(g.mav.rc_channels_override_encode(1, 1, *[0] * 7, 1900))
    assert v.interlock_engaged(g.now)
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_FAILED
    g.run(3.2)
    assert not v.interlock_engaged(g.now)


def test_guided_velocity_times_out_after_3_s_position_persists() -> None:
    g = flying()
    v = g.v
    mask_vel = 0b110111000111
    g.send(g.mav.set_position_target_local_ned_encode(0, 1, 1, 1, mask_vel, 0, 0, 0, 1.0, 0, 0,
                                                      0, 0, 0, 0, 0))  # fmt: skip
    g.run(2.5)
    assert v.flight.dyn.vn > 0.8
    g.run(4.0)
    assert abs(v.flight.dyn.vn) < 0.1  # stopped: the velocity command timed out
    g.send(g.mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0b110111111000, 3.0, 3.0,
                                                      -10.0, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    g.run(15.0)
    d = v.flight.dyn
    assert math.hypot(d.n - 3.0, d.e - 3.0) < 0.1  # long after 3 s, still held


def test_parameters_list_read_and_set() -> None:
    v = SimVehicle("ardupilot", HOME)
    g = Gcs(v)
    values = [
        m for m in g.send(g.mav.param_request_list_encode(1, 1)) if m.get_type() == "PARAM_VALUE"
    ]
    assert len(values) == len(v.params) and values[0].param_count == len(v.params)
    out = g.send(g.mav.param_set_encode(1, 1, b"PSC_POSXY_P", 0.5, M.MAV_PARAM_TYPE_REAL32))
    assert out[0].param_value == 0.5 and v.flight.ap.pos_xy_p == 0.5
    assert g.send(g.mav.param_set_encode(1, 1, b"NO_SUCH", 1.0, 9)) == []
    out = g.send(g.mav.mission_request_list_encode(1, 1))
    assert out[0].get_type() == "MISSION_COUNT" and out[0].count == 0


def test_px4_offboard_needs_a_set_point_stream_and_falls_back() -> None:
    g = flying("px4")
    v = g.v
    # PX4 SITL answers DO_SET_MODE twice, ACCEPTED and then its commander's refusal
    acks = g.acks(M.MAV_CMD_DO_SET_MODE, 1, 6)
    assert [a.result for a in acks] == [0, M.MAV_RESULT_TEMPORARILY_REJECTED]
    assert v.statustexts[-1] == "Switching to Offboard is currently not available"
    sp = g.mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0b100111111000, 2.0, 0.0, -10.0,
                                                    0, 0, 0, 0, 0, 0, 0, 0)  # fmt: skip
    g.stream(sp, 3)
    assert [a.result for a in g.acks(M.MAV_CMD_DO_SET_MODE, 1, 6)] == [0, 0]
    g.stream(sp, 60)
    assert abs(v.flight.dyn.n - 2.0) < 0.2 and v.mode_name == "OFFBOARD"
    g.run(1.5)  # the stream stops for longer than COM_OF_LOSS_T (1 s)
    assert v.mode_name != "OFFBOARD" and "offboard" in v.failsafe
    assert v.mode_name == "AUTO.RTL"  # COM_OBL_RC_ACT 0 (position) without RC: PX4 returns
    assert "Failsafe activated" in v.statustexts


def test_px4_shows_the_mode_asked_before_the_landing_again_once_disarmed() -> None:
    """PX4 SITL, measured: OFFBOARD, the set-points stop, COM_OBL_RC_ACT 4 lands it (AUTO.LAND);
    disarmed on the ground, its HEARTBEAT says OFFBOARD again (UserModeIntention::onDisarm).
    The same after a NAV_LAND; AUTO.LOITER, asked last, is what a landing from it comes back
    to."""
    g = flying("px4", up_m=5.0)
    v = g.v
    v.params.set("COM_OBL_RC_ACT", 4.0)
    sp = g.mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0b100111111000, 0.0, 0.0, -5.0,
                                                    0, 0, 0, 0, 0, 0, 0, 0)  # fmt: skip
    g.stream(sp, 20)
    assert [a.result for a in g.acks(M.MAV_CMD_DO_SET_MODE, 1, 6)] == [0, 0]
    g.run(1.5)  # the stream stops
    assert v.mode_name == "AUTO.LAND" and v.flight.armed
    g.run(30.0)
    assert not v.flight.armed and v.mode_name == "OFFBOARD"
    g.command(M.MAV_CMD_DO_SET_MODE, 1, 4, 3)  # AUTO.LOITER, asked
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, HOME[2] + 3.0).result == 0
    g.run(12.0)
    assert g.command(M.MAV_CMD_NAV_LAND).result == 0
    g.run(30.0)
    assert not v.flight.armed and v.mode_name == "AUTO.LOITER"


def test_px4_hold_entered_moving_stops_where_its_braking_ends() -> None:
    """PX4's Hold on a multicopter holds the braking's end, not where it began (measured on PX4
    SITL after OFFBOARD loss at 5-6 m/s: hovering 4-9 m on): v * (v / (2 MPC_ACC_HOR) + 0.6)."""
    g = flying("px4", up_m=5.0)
    v, d = g.v, g.v.flight.dyn
    v.params.set("COM_OBL_RC_ACT", 5.0)  # hold
    sp = g.mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0b100111111000, 80.0, 0.0, -5.0,
                                                    0, 0, 0, 0, 0, 0, 0, 0)  # fmt: skip
    g.send(sp)
    g.run(0.1)
    g.command(M.MAV_CMD_DO_SET_MODE, 1, 6)  # OFFBOARD
    g.stream(sp, 40)  # 4 s towards a point 80 m north
    assert v.mode_name == "OFFBOARD" and d.vn > 3.0
    while v.mode_name == "OFFBOARD":  # the stream stops: COM_OF_LOSS_T, then Hold
        at, speed = d.n, d.vn
        g.run(0.02)
    assert v.mode_name == "AUTO.LOITER"
    g.run(20.0)
    ahead = speed * (speed / 6.0 + 0.6)
    assert ahead > 3.0 and abs(d.n - (at + ahead)) < 0.5, (d.n - at, ahead)
    assert math.hypot(d.vn, d.ve) < 0.1


def test_geofence_breach_returns_home() -> None:
    v = SimVehicle("ardupilot", HOME, params={**FAST, "FENCE_RADIUS": 20.0})
    g = Gcs(v)
    g.run(1.5)
    g.command(M.MAV_CMD_DO_SET_MODE, 1, 4)
    g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    g.command(M.MAV_CMD_DO_AUX_FUNCTION, 32, 2)
    g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10)
    g.run(12.0)
    g.send(g.mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0b110111111000, 40.0, 0, -10,
                                                      0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    g.run(15.0)
    assert v.mode_name == "RTL" and v.flight.dyn.n < 25.0


# --- cargo -----------------------------------------------------------------------------------


class Deck(StaticDeck):
    """A deck whose reported velocity a test can set."""

    moving = (0.0, 0.0)

    def velocity_ne(self) -> tuple[float, float]:
        return self.moving

    def point_velocities(self) -> tuple[tuple[float, float], ...]:
        return (self.moving,) * 8


def deck_under(north_m: float, east_m: float, deck_alt_m: float) -> Deck:
    """A still deck with grab point 1 at (north, east) and place point 5 ten metres east."""
    pts = []
    for i in range(8):
        n = north_m + (i % 4) * 2.0
        e = east_m + (10.0 if i >= 4 else 0.0)
        pts.append(flat_earth_point(HOME[0], HOME[1], n, e))
    return Deck(pts, deck_alt_m)


def goto(g: Gcs, n: float, e: float, up: float, seconds: float = 15.0) -> None:
    g.send(g.mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0b110111111000, n, e, -up,
                                                      0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    g.run(seconds)


def gripper(g: Gcs, grab: bool) -> str:
    g.command(M.MAV_CMD_DO_GRIPPER, 1, 1 if grab else 0)
    return g.texts()[-1]


def test_grab_succeeds_only_over_the_bucket_at_hook_height() -> None:
    deck = deck_under(5.0, 5.0, HOME[2] + 1.0)  # the deck 1 m above home
    g = flying(deck=deck)
    v = g.v
    hook_up = 1.0 + 0.3 + v.params["SIM_HOOK_M"]  # handle 0.3 m above the deck
    goto(g, 5.4, 5.0, hook_up)
    assert "0.4" in gripper(g, True)  # 0.4 m off: refused
    goto(g, 5.0, 5.0, hook_up + 1.0)
    assert "handle" in gripper(g, True)  # too high
    goto(g, 5.1, 5.0, hook_up)
    assert gripper(g, True) == "Gripper: grabbed bucket 1"
    g.run(0.1)
    assert v.flight.dyn.payload_kg == v.params["SIM_BUCKET_KG"]
    goto(g, 5.0, 15.1, hook_up + 2.0)
    assert gripper(g, False) == "Gripper: bucket 1 delivered to point 5"
    log = v.cargo.log.as_dict()
    assert log["delivered"] == [1] and log["grab_attempts"] == 3
    g.run(0.1)
    assert v.flight.dyn.payload_kg == 0.0 and v.cargo.carried is None


def test_grab_refused_when_moving_against_the_deck_and_release_elsewhere_drops() -> None:
    deck = deck_under(5.0, 5.0, HOME[2] + 1.0)
    g = flying(deck=deck)
    v = g.v
    hook_up = 1.0 + 0.3 + v.params["SIM_HOOK_M"]
    goto(g, 5.0, 5.0, hook_up)
    deck.moving = (0.5, 0.0)  # the deck says it moves at 0.5 m/s; the helicopter hovers
    assert "0.50 m/s against the deck" in gripper(g, True)
    deck.moving = (0.0, 0.0)
    goto(g, 7.0, 5.0, hook_up)  # over bucket 2
    assert gripper(g, True) == "Gripper: grabbed bucket 2"
    goto(g, 7.0, 10.0, hook_up + 2.0)
    assert gripper(g, False).startswith("Gripper: bucket 2 dropped")
    assert v.cargo.log.as_dict()["dropped"] == [2]


def test_every_message_takes_the_next_sequence_number() -> None:
    """A receiver reads MAVLink loss from the sequence: it must advance by one per message."""
    import itertools

    from pymavlink.dialects.v20 import ardupilotmega as mav2

    v = SimVehicle("px4")
    out = b""
    t = 0.0
    for k in range(1000):
        t += 0.004
        v.step(t, 0.004)
        if k % 5 == 0:
            out += v.tick(t)
    parser = mav2.MAVLink(None)
    msgs = parser.parse_buffer(out) or []
    seqs = [m.get_seq() for m in msgs]
    assert len(seqs) > 100
    assert all((b - a) % 256 == 1 for a, b in itertools.pairwise(seqs))


def test_px4_refuses_an_early_arm_in_px4s_words_and_chunks() -> None:
    """As PX4 SITL answers an arm before its checks pass: the check's text, the refusal in two
    STATUSTEXT chunks of one id, and COMMAND_ACK TEMPORARILY_REJECTED."""
    v = SimVehicle("px4", HOME)  # GPS and estimator not ready for SIM_GPS_DELAY
    g = Gcs(v)
    g.run(0.5)
    (ack,) = g.acks(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == M.MAV_RESULT_TEMPORARILY_REJECTED and not v.flight.armed
    texts = [(m.text, m.id, m.chunk_seq) for m in g.got if m.get_type() == "STATUSTEXT"]
    (denied_id,) = {i for _, i, s in texts if s == 1}
    assert texts[-3:] == [
        ("Preflight Fail: heading estimate not stable", 0, 0),
        ("Arming denied: Resolve system health failures firs", denied_id, 0),
        ("t", denied_id, 1),
    ]
    assert denied_id != 0


# --- FOLLOW as ArduPilot's AP_Follow takes its lead ------------------------------------------


def _lead(g: Gcs, sysid: int, north_m: float, rel_alt_m: float, hdg_cdeg: int = 0) -> None:
    """A GLOBAL_POSITION_INT from system ``sysid``, ``north_m`` north of home."""
    lat, lon = flat_earth_point(HOME[0], HOME[1], north_m, 0.0)
    mav = M.MAVLink(None, sysid, 1)
    msg = mav.global_position_int_encode(round(g.now * 1000), round(lat * 1e7),
                                         round(lon * 1e7), round((HOME[2] + 50.0) * 1000),
                                         round(rel_alt_m * 1000), 0, 0, 0, hdg_cdeg)  # fmt: skip
    g.v.feed(msg.pack(mav), g.now)


def _follow(g: Gcs, sysid: int, north_m: float, rel_alt_m: float, seconds: float) -> None:
    for _ in range(round(seconds / 0.05)):
        _lead(g, sysid, north_m, rel_alt_m)
        g.run(0.05)


def test_follow_is_refused_until_foll_enable() -> None:
    g = flying()
    assert g.v.params["FOLL_ENABLE"] == 0.0  # ArduPilot's default
    assert g.command(M.MAV_CMD_DO_SET_MODE, 1, 23).result == M.MAV_RESULT_DENIED
    assert "Set FOLL_ENABLE = 1" in g.texts()
    g.send(g.mav.param_set_encode(1, 1, b"FOLL_ENABLE", 1.0, 6))
    assert g.command(M.MAV_CMD_DO_SET_MODE, 1, 23).result == M.MAV_RESULT_ACCEPTED


def test_follow_takes_the_first_lead_heard_and_its_relative_altitude() -> None:
    """FOLL_SYSID 0: the first sender of GLOBAL_POSITION_INT becomes the lead (written into
    FOLL_SYSID); another system's are ignored; FOLL_ALT_TYPE 1 flies relative_alt plus the
    offset (alt, 50 m above home here, is not used)."""
    g = flying()
    for name, value in (("FOLL_ENABLE", 1.0), ("FOLL_OFS_X", -3.0), ("FOLL_OFS_Z", -8.0)):
        g.send(g.mav.param_set_encode(1, 1, name.encode(), value, 9))
    assert g.command(M.MAV_CMD_DO_SET_MODE, 1, 23).result == M.MAV_RESULT_ACCEPTED
    _follow(g, 17, 20.0, 2.0, 1.0)
    assert g.v.params["FOLL_SYSID"] == 17.0
    _lead(g, 18, -40.0, 2.0)  # another system: not the lead
    _follow(g, 17, 20.0, 2.0, 30.0)
    d = g.v.flight.dyn
    assert abs(d.n - 17.0) < 0.3 and abs(d.e) < 0.3 and abs(d.u - 10.0) < 0.3, (d.n, d.e, d.u)


def test_zero_offsets_keep_the_separation_and_come_back_to_zero() -> None:
    """All FOLL_OFS_* 0: on the first target they become the helicopter's place from the lead
    (AP_Follow::init_offsets_if_required), and are 0 again when FOLLOW ends."""
    g = flying()
    g.send(g.mav.param_set_encode(1, 1, b"FOLL_ENABLE", 1.0, 6))
    assert g.command(M.MAV_CMD_DO_SET_MODE, 1, 23).result == M.MAV_RESULT_ACCEPTED
    _follow(g, 17, 12.0, 0.0, 20.0)
    p = g.v.params
    assert (p["FOLL_OFS_X"], p["FOLL_OFS_Y"], p["FOLL_OFS_Z"]) == pytest.approx(
        (-12.0, 0.0, -10.0), abs=0.3
    )
    d = g.v.flight.dyn
    assert abs(d.n) < 0.3 and abs(d.u - 10.0) < 0.3  # where it was: the separation kept
    assert g.command(M.MAV_CMD_DO_SET_MODE, 1, 4).result == M.MAV_RESULT_ACCEPTED
    assert (p["FOLL_OFS_X"], p["FOLL_OFS_Y"], p["FOLL_OFS_Z"]) == (0.0, 0.0, 0.0)
