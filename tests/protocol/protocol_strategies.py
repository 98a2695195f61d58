"""Hypothesis strategies for platform-link messages and hostile byte streams."""

from __future__ import annotations

import binascii
import struct

from hypothesis import strategies as st

from protocol import Ack, Decoder, Message, Status, Survey, Targets, encode
from protocol.codec import ACK_LAYOUT, STATUS_LAYOUT, SURVEY_LAYOUT, TARGETS_LAYOUT, wire_size
from protocol.messages import MSG_ACK, MSG_STATUS, MSG_SURVEY, MSG_TARGETS, PAYLOAD_LEN, WEEK_MS

MAGIC = b"\xeb\x90"
seqs = st.integers(0, 255)


@st.composite
def targets(draw: st.DrawFn) -> Targets:
    lat1 = draw(st.floats(-89.0, 89.0))
    lon1 = draw(st.floats(-179.0, 179.0))
    delta = st.floats(-0.00327, 0.00327)
    points = [(lat1, lon1)] + [(lat1 + draw(delta), lon1 + draw(delta)) for _ in range(7)]
    speed = st.floats(-35.3, 35.3)  # any direction inside the 50 m/s limit
    heading = draw(st.floats(-1e4, 1e4))
    return Targets(tuple(points), draw(speed), draw(speed), heading)


@st.composite
def statuses(draw: st.DrawFn) -> Status:
    lat = st.floats(-90.0, 90.0)
    lon = st.floats(-180.0, 180.0)
    hdop = draw(st.none() | st.floats(0.0, 655.34))
    return Status(
        draw(lat),
        draw(lon),
        draw(st.floats(-500.0, 1e4)),
        draw(lat),
        draw(lon),
        draw(st.integers(0, WEEK_MS - 1)),
        draw(st.integers(0, 8)),
        draw(st.integers(0, 255)),
        hdop,
        draw(st.integers(0, 255)),
        draw(st.integers(0, 255)),
    )


@st.composite
def surveys(draw: st.DrawFn) -> Survey:
    metres = st.floats(-700.0, 700.0)  # inside the 1 km reach
    offsets = tuple((draw(metres), draw(metres)) for _ in range(8))
    return Survey(draw(st.integers(0, 2**32 - 1)), offsets)


acks = st.builds(Ack, st.integers(0, 255), st.integers(0, 255), st.integers(0, 2))
#: Messages the encoder takes and the receiver yields.
messages = st.one_of(targets(), statuses(), surveys(), acks)


# --- CRC-valid frames with any values at all ----------------------------------------------


def forge(msg_id: int, payload: bytes, seq: int = 0) -> bytes:
    """A whole envelope with a valid CRC around any payload (as a forger, or a fault, makes)."""
    body = bytes((msg_id, seq, len(payload))) + payload
    return MAGIC + body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF))


NAN, INF = float("nan"), float("inf")
#: Doubles a receiver must judge: non-finite, just past the edges, far off, or sane.
hostile_doubles = st.one_of(
    st.sampled_from([NAN, -NAN, INF, -INF, 90.0, -90.0, 90.0001, 180.0, -180.0001, 1e300]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-91.0, 91.0),
    st.floats(-181.0, 181.0),
)
int16s = st.integers(-32768, 32767)


@st.composite
def forged_targets(draw: st.DrawFn) -> bytes:
    speed = st.one_of(int16s, st.integers(-3600, 3600))  # near the 50 m/s limit, and past it
    heading = st.one_of(int16s, st.sampled_from([-18001, -18000, 17999, 18000]))
    payload = TARGETS_LAYOUT.pack(
        draw(hostile_doubles),
        draw(hostile_doubles),
        *draw(st.lists(int16s, min_size=14, max_size=14)),
        draw(speed),
        draw(speed),
        draw(heading),
    )
    return forge(MSG_TARGETS, payload, draw(seqs))


@st.composite
def forged_statuses(draw: st.DrawFn) -> bytes:
    alt = st.one_of(
        st.sampled_from([NAN, INF, -INF, -500.0, -500.5, 1e4, 10000.5, 3.4e38]),
        st.floats(width=32),
        st.floats(-600.0, 10001.0),
    )
    payload = STATUS_LAYOUT.pack(
        draw(hostile_doubles),
        draw(hostile_doubles),
        draw(alt),
        draw(hostile_doubles),
        draw(hostile_doubles),
        draw(st.one_of(st.integers(0, 2**32 - 1), st.sampled_from([WEEK_MS - 1, WEEK_MS]))),
        draw(st.integers(0, 255)),
        draw(st.integers(0, 255)),
        draw(st.integers(0, 65535)),
        draw(st.integers(0, 255)),
        draw(st.integers(0, 255)),
    )
    return forge(MSG_STATUS, payload, draw(seqs))


@st.composite
def forged_surveys(draw: st.DrawFn) -> bytes:
    mm = st.one_of(st.integers(-(2**31), 2**31 - 1), st.integers(-1_000_001, 1_000_001))
    offsets = draw(st.lists(mm, min_size=16, max_size=16))
    payload = SURVEY_LAYOUT.pack(draw(st.integers(0, 2**32 - 1)), *offsets)
    return forge(MSG_SURVEY, payload, draw(seqs))


@st.composite
def forged_acks(draw: st.DrawFn) -> bytes:
    fields = [draw(st.integers(0, 255)) for _ in range(4)]
    return forge(MSG_ACK, ACK_LAYOUT.pack(*fields), draw(seqs))


#: CRC-valid frames of every type whose values may be anything: the receiver judges them.
forged_frames = st.one_of(forged_targets(), forged_statuses(), forged_surveys(), forged_acks())


def decode_all(
    data: bytes, cuts: list[int] | None = None, decoder: Decoder | None = None
) -> tuple[list[Message], Decoder]:
    """Stream ``data`` through a (fresh) Decoder cut at ``cuts`` (sorted offsets), then finish."""
    decoder = decoder or Decoder()
    out: list[Message] = []
    prev = 0
    for cut in [*(cuts or []), len(data)]:
        out += decoder.feed(data[prev:cut])
        prev = cut
    out += decoder.finish()
    return out, decoder


def close(a: float, b: float, tol: float) -> bool:
    return abs(a - b) <= tol


def angle_close(a_deg: float, b_deg: float, tol: float) -> bool:
    return abs((a_deg - b_deg + 180.0) % 360.0 - 180.0) <= tol


def flip_bit(frame: bytes, bit: int) -> bytes:
    b = bytearray(frame)
    b[bit // 8] ^= 1 << (bit % 8)
    return bytes(b)


# --- pieces of hostile streams -----------------------------------------------------------


@st.composite
def frames(draw: st.DrawFn) -> bytes:
    return encode(draw(messages), draw(seqs))


quiet_noise = st.binary(max_size=24).map(lambda b: b.replace(b"\xeb", b"\x00"))


@st.composite
def stray_magics(draw: st.DrawFn) -> bytes:
    """A magic that a receiver rejects at once: bad msg_id, or a len its msg_id does not take."""
    kind = draw(st.sampled_from(["alone", "bad_id", "bad_len"]))
    if kind == "alone":
        return MAGIC
    if kind == "bad_id":
        return MAGIC + bytes([draw(st.integers(5, 255).filter(lambda v: v != 0xEB))])
    mid = draw(st.sampled_from([MSG_TARGETS, MSG_STATUS, MSG_SURVEY, MSG_ACK]))
    length = draw(st.integers(0, 255).filter(lambda v: v not in (PAYLOAD_LEN[mid], 0xEB)))
    return MAGIC + bytes([mid, draw(seqs), length])


@st.composite
def hostile_piece(draw: st.DrawFn) -> bytes:
    """Any piece of a bad link: frames whole, cut, corrupted, headers claiming bytes, noise."""
    kind = draw(
        st.sampled_from(
            [
                "frame",
                "frame",
                "forged",
                "flip",
                "cut",
                "header",
                "stray",
                "noise",
                "nested",
                "magics",
            ]
        )
    )
    if kind == "frame":
        return draw(frames())
    if kind == "forged":
        return draw(forged_frames)
    if kind == "flip":
        f = draw(frames())
        return flip_bit(f, draw(st.integers(0, 8 * len(f) - 1)))
    if kind == "cut":
        f = draw(frames())
        return f[: draw(st.integers(0, len(f) - 1))]
    if kind == "header":  # a header that passes, then whatever follows
        mid = draw(st.sampled_from([MSG_TARGETS, MSG_STATUS, MSG_SURVEY, MSG_ACK]))
        return MAGIC + bytes([mid, draw(seqs), PAYLOAD_LEN[mid]])
    if kind == "stray":
        return draw(stray_magics())
    if kind == "nested":  # a valid frame inside a corrupted one
        outer = bytearray(draw(frames()))
        inner = draw(frames())
        at = draw(st.integers(2, len(outer)))
        return bytes(outer[:at]) + inner + bytes(outer[at:])
    if kind == "magics":
        return MAGIC * draw(st.integers(1, 4)) + b"\xeb" * draw(st.integers(0, 2))
    return draw(st.binary(max_size=40))


hostile_streams = st.lists(hostile_piece(), max_size=16).map(b"".join)


@st.composite
def cuts_for(draw: st.DrawFn, data: bytes) -> list[int]:
    return sorted(draw(st.lists(st.integers(0, len(data)), max_size=12)))


def total_wire(ms: list[Message]) -> int:
    return sum(wire_size(m.msg_id) for m in ms)
