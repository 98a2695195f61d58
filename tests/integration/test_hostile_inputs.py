"""The property: whatever valid-CRC platform frames and MAVLink messages (from any system) reach
a running mission, nothing raises out of the bridge and every set-point it sends is finite and
inside the geofence, with the heartbeat going on (hypothesis, virtual clock).

Values are arbitrary (NaN, infinities, huge, off the spec's scale, any sequence number), and
a TARGETS frame may also be placed a few metres off the platform's true points, where the jump
gate lets it through. The input checks (values, identity, the gate) must take all of it: no
``internal fault`` alarm (the supervisor is the last line, not the defence) and no set-point
refused by the output guard. With ``DECKHAND_HOSTILE_REPORT=FILE`` each input that caused one
is also written to FILE, a line each. ``DECKHAND_HOSTILE_EXAMPLES`` (25) sets how many inputs
are tried.
"""

from __future__ import annotations

import math
import os
import struct
from typing import Any

import pytest
from hostile_run import Injection, check, platform_frame, run_hostile
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.pilot.mavlink_side import pack_next
from gcs.demo.run import DemoContext
from protocol.codec import STATUS_LAYOUT, SURVEY_LAYOUT, TARGETS_LAYOUT

pytestmark = pytest.mark.timeout(600)
EXAMPLES = int(os.environ.get("DECKHAND_HOSTILE_EXAMPLES", "25"))

any_double = st.floats(allow_nan=True, allow_infinity=True)
any_float32 = st.floats(allow_nan=True, allow_infinity=True, width=32)
int16 = st.integers(-(2**15), 2**15 - 1)
uint8, uint16 = st.integers(0, 255), st.integers(0, 2**16 - 1)
uint32, int32 = st.integers(0, 2**32 - 1), st.integers(-(2**31), 2**31 - 1)


@st.composite
def targets_near(draw: st.DrawFn) -> Any:
    """A TARGETS frame made when it is fed: the true points, the first moved by (dn, de) m or
    replaced by any value, deltas, speeds and heading raw."""
    dn = draw(st.one_of(st.floats(-3, 3), any_double))
    de = draw(st.floats(-3, 3))
    rest = draw(st.tuples(*[int16] * 17))
    seq = draw(uint8)

    def make(ctx: DemoContext) -> bytes:
        lat, lon = ctx.system.platform.sim.point_positions()[0]
        lat1 = lat + dn / 111_320.0 if math.isfinite(dn) else dn
        lon1 = lon + de / (111_320.0 * math.cos(math.radians(lat)))
        return platform_frame(1, TARGETS_LAYOUT.pack(lat1, lon1, *rest), seq)

    return make


targets_any = st.builds(
    lambda lat, lon, rest, seq: platform_frame(1, TARGETS_LAYOUT.pack(lat, lon, *rest), seq),
    any_double, any_double, st.tuples(*[int16] * 17), uint8,
)  # fmt: skip
status_any = st.builds(
    lambda a, b, alt, c, d, tow, fix, sats, hdop, flags, sid, seq: platform_frame(
        2, STATUS_LAYOUT.pack(a, b, alt, c, d, tow, fix, sats, hdop, flags, sid), seq
    ),
    any_double, any_double, any_float32, any_double, any_double, uint32, uint8, uint8, uint16,
    uint8, uint8, uint8,
)  # fmt: skip
survey_any = st.builds(
    lambda sid, offs, seq: platform_frame(3, SURVEY_LAYOUT.pack(sid, *offs), seq),
    uint32, st.tuples(*[int32] * 16), uint8,
)  # fmt: skip
ack_any = st.builds(
    lambda b, seq: platform_frame(4, bytes(b), seq), st.binary(min_size=4, max_size=4), uint8
)
platform_frames = st.one_of(targets_near(), targets_any, status_any, survey_any, ack_any)


def mav_message(kind: str, fields: tuple[Any, ...]) -> Any:
    return getattr(mavlink.MAVLink(None), f"{kind.lower()}_encode")(*fields)


MAV_FIELDS: dict[str, Any] = {
    "HEARTBEAT": st.tuples(uint8, st.sampled_from([3, 12, 8]) | uint8, uint8, uint32, uint8),
    "GLOBAL_POSITION_INT": st.tuples(uint32, int32, int32, int32, int32, int16, int16, int16,
                                     uint16),
    "ATTITUDE": st.tuples(uint32, *[any_float32] * 6),
    "COMMAND_ACK": st.tuples(st.sampled_from([400, 176, 22, 211, 21, 20, 511]) | uint16, uint8),
    "STATUSTEXT": st.tuples(uint8, st.binary(max_size=50)),
    "GPS_RAW_INT": st.tuples(st.integers(0, 2**64 - 1), uint8, int32, int32, int32, uint16,
                             uint16, uint16, uint16, uint8),
    "SYS_STATUS": st.tuples(uint32, uint32, uint32, uint16, uint16, int16, st.integers(-128, 127),
                            uint16, uint16, uint16, uint16, uint16, uint16),
    "EKF_STATUS_REPORT": st.tuples(uint16, *[any_float32] * 5),
}  # fmt: skip


@st.composite
def mavlink_frames(draw: st.DrawFn) -> bytes:
    """One pymavlink-encoded message of any of these kinds, from any system and component."""
    kind = draw(st.sampled_from(sorted(MAV_FIELDS)))
    msg = mav_message(kind, draw(MAV_FIELDS[kind]))
    sender = mavlink.MAVLink(None, draw(st.sampled_from([1, 2, 255]) | uint8), draw(uint8))
    sender.seq = draw(uint8)
    return pack_next(msg, sender)


injections = st.lists(
    st.one_of(
        st.builds(Injection, st.floats(0, 0.5), st.just("platform"), platform_frames),
        st.builds(Injection, st.floats(0, 0.5), st.just("vehicle"), mavlink_frames()),
    ),
    max_size=25,
)

REPORT = os.environ.get("DECKHAND_HOSTILE_REPORT")  # a file: each input with a fault, a line


@pytest.mark.slow  # about a second an example
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(injections)
def test_hostile_input_never_stops_the_bridge_nor_moves_a_setpoint_out(
    items: list[Injection],
) -> None:
    out = run_hostile(items)
    check(out)
    faults = out.alarms("internal fault") + out.alarms("set-point refused")
    if REPORT and faults:
        with open(REPORT, "a") as fh:
            fh.write(f"{faults!r} <- {[(i.link, _shown(i.data)) for i in items]!r}\n")
    assert faults == [], f"the input checks let through what the supervisor had to catch: {faults}"


def _shown(data: Any) -> str:
    return data.hex() if isinstance(data, bytes) else "targets near the true points"


def test_the_check_can_fail() -> None:
    """A set-point off the wire outside the fence, or not finite, is caught by the check."""
    from types import SimpleNamespace

    from hostile_run import setpoint_problem

    home = SimpleNamespace(lat_deg=32.0, lon_deg=-117.0, alt_m=10.0)
    sp = SimpleNamespace(lat_int=320000000, lon_int=-1170000000, alt=12.0, vx=0.0, vy=0.0,
                         vz=0.0, yaw=0.0)  # fmt: skip
    assert setpoint_problem(sp, home, 100.0, 30.0) == ""
    far = SimpleNamespace(**{**vars(sp), "lat_int": 320000000 + 10_000})
    assert "from take-off" in setpoint_problem(far, home, 100.0, 30.0)
    high = SimpleNamespace(**{**vars(sp), "alt": 41.0})
    assert "above take-off" in setpoint_problem(high, home, 100.0, 30.0)
    nan = SimpleNamespace(**{**vars(sp), "vx": math.nan})
    assert "not finite" in setpoint_problem(nan, home, 100.0, 30.0)
    assert struct.calcsize("<dd14hhhh") == TARGETS_LAYOUT.size
