"""Hypothesis strategies for platform-link messages and hostile byte streams."""

from __future__ import annotations

from hypothesis import strategies as st

from protocol import Ack, Decoder, Message, Status, Survey, Targets, encode
from protocol.codec import wire_size
from protocol.messages import MSG_ACK, MSG_STATUS, MSG_SURVEY, MSG_TARGETS, PAYLOAD_LEN

MAGIC = b"\xeb\x90"
seqs = st.integers(0, 255)


@st.composite
def targets(draw: st.DrawFn) -> Targets:
    lat1 = draw(st.floats(-89.0, 89.0))
    lon1 = draw(st.floats(-179.0, 179.0))
    delta = st.floats(-0.00327, 0.00327)
    points = [(lat1, lon1)] + [(lat1 + draw(delta), lon1 + draw(delta)) for _ in range(7)]
    speed = st.floats(-327.0, 327.0)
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
        draw(st.floats(-1e4, 1e5)),
        draw(lat),
        draw(lon),
        draw(st.integers(0, 2**32 - 1)),
        draw(st.integers(0, 6)),
        draw(st.integers(0, 255)),
        hdop,
        draw(st.integers(0, 255)),
        draw(st.integers(0, 255)),
    )


@st.composite
def surveys(draw: st.DrawFn) -> Survey:
    metres = st.floats(-2e6, 2e6)
    offsets = tuple((draw(metres), draw(metres)) for _ in range(8))
    return Survey(draw(st.integers(0, 2**32 - 1)), offsets)


acks = st.builds(Ack, st.integers(0, 255), st.integers(0, 255), st.integers(0, 2))
messages = st.one_of(targets(), statuses(), surveys(), acks)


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
            ["frame", "frame", "flip", "cut", "header", "stray", "noise", "nested", "magics"]
        )
    )
    if kind == "frame":
        return draw(frames())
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
