"""Coverage-guided fuzzing of the streaming Decoder and the whole-capture decoder (atheris).

    python tests/fuzz/fuzz_decoder.py -max_total_time=60          # a bounded run
    python tests/fuzz/fuzz_decoder.py --make-corpus fuzz-corpus    # seed: valid messages
    python tests/fuzz/fuzz_decoder.py fuzz-corpus -max_total_time=600

Each input is cut points and a stream: the first byte says how many cuts (0-7), each cut is
the next two bytes (little-endian, taken modulo the stream's length), and the rest is the
stream. ``check_one_input`` feeds the stream to a Decoder in those chunks, to another all at
once, to a third in those chunks that takes every feed through its numpy pass, and to
``decode_capture_columns``, and asserts that:

- nothing raises;
- all four give the same messages and the same counts, refuse the same messages for their
  values with the same descriptions, and every byte is counted (in a yielded message or
  discarded);
- every yielded message passes the receiver's value rules (protocol.messages);
- every yielded message came from the input: re-encoded, its bytes are in the stream. The one
  exception is a CRC-valid payload the encoder would never write (a non-zero reserved byte,
  a -0.0, a value the encoder rounds otherwise): the fuzzer can forge CRCs, since it sees the
  comparison. Then the stream must hold, in order, a CRC-valid envelope with that msg_id
  and seq whose payload decodes to the same message, and re-encoding, where the encoder takes
  the values, must give a message that decodes back to the same values.

The name does not start with ``test_``, so pytest does not collect it; tests/fuzz/test_fuzz.py
runs ``check_one_input`` on hypothesis-made inputs in CI.
"""

from __future__ import annotations

import binascii
import sys

if __name__ == "__main__":
    import atheris

    # The numpy modules run on every input but are not instrumented: atheris's comparison
    # tracing keeps memory for every comparison of numpy arrays (about 5 KB per input here,
    # 2 GB, libFuzzer's limit, in a few minutes), and their branches are few.
    numpy_modules = [
        "protocol.capture",
        "protocol.capture_build",
        "protocol.capture_columns",
        "protocol.columns",
        "protocol.crc_numpy",
    ]
    with atheris.instrument_imports(include=["protocol"], exclude=numpy_modules):
        from protocol import Decoder, EncodeError, Message, encode
        from protocol.capture import decode_capture_columns
        from protocol.codec import decode_payload, wire_size
        from protocol.messages import INVALID_KEPT, check
else:
    from protocol import Decoder, EncodeError, Message, encode
    from protocol.capture import decode_capture_columns
    from protocol.codec import decode_payload, wire_size
    from protocol.messages import INVALID_KEPT, check

MAGIC = b"\xeb\x90"


def split_input(data: bytes) -> tuple[bytes, list[int]]:
    """The stream and its sorted cut points, from one fuzzer input."""
    if not data:
        return b"", []
    count = data[0] % 8
    head = 1 + 2 * count
    stream = data[head:]
    raw = data[1:head]
    cuts = [int.from_bytes(raw[k : k + 2], "little") for k in range(0, len(raw) - 1, 2)]
    return stream, sorted(c % (len(stream) + 1) for c in cuts)


def _stream(
    stream: bytes, cuts: list[int], bulk_at: int | None = None
) -> tuple[list[Message], Decoder]:
    decoder = Decoder() if bulk_at is None else Decoder(bulk_at=bulk_at)
    out: list[Message] = []
    prev = 0
    for cut in [*cuts, len(stream)]:
        out += decoder.feed(stream[prev:cut])
        prev = cut
    out += decoder.finish()
    return out, decoder


def _came_from(stream: bytes, messages: list[Message]) -> None:
    at = 0
    for m in messages:
        size = wire_size(m.msg_id)
        key = repr(m)
        while True:
            at = stream.index(MAGIC + bytes((m.msg_id, m.seq)), at)  # ValueError: not there
            frame = stream[at : at + size]
            body_ok = len(frame) == size and frame[4] == size - 7
            crc_ok = body_ok and binascii.crc_hqx(frame[2:-2], 0xFFFF) == int.from_bytes(
                frame[-2:], "little"
            )
            if crc_ok and repr(decode_payload(m.msg_id, frame[5:-2], m.seq)) == key:
                break
            at += 1
        try:
            again = encode(m, m.seq)
        except EncodeError:
            at += size
            continue  # a value the encoder refuses: it could only have been forged
        if again != frame:
            assert repr(decode_payload(m.msg_id, again[5:-2], m.seq)) == key, (m, frame)
        at += size


def check_one_input(data: bytes) -> None:
    """The fuzz target's body: raises AssertionError (or anything else) on a finding."""
    stream, cuts = split_input(data)
    chunked, d1 = _stream(stream, cuts)
    whole, d2 = _stream(stream, [])
    bulk, d3 = _stream(stream, cuts, bulk_at=0)  # every feed through the numpy pass
    cols = decode_capture_columns(stream)
    captured, stats = cols.messages(), cols.stats
    assert repr(chunked) == repr(whole) == repr(bulk) == repr(captured)
    assert d1.stats == d2.stats == d3.stats == stats, (d1.stats, d2.stats, d3.stats, stats)
    assert stats.bytes_discarded + sum(wire_size(m.msg_id) for m in whole) == len(stream)
    assert stats.total_messages == len(whole)
    notes = d1.take_invalid()
    assert notes == d2.take_invalid() == d3.take_invalid() == list(cols.invalid)
    assert len(notes) == min(stats.invalid_values, INVALID_KEPT)
    assert all(check(m) is None for m in whole)
    _came_from(stream, whole)


def seed_inputs() -> list[bytes]:
    """Fuzzer inputs holding valid messages of every type, whole, cut and mixed."""
    from protocol import Ack, Status, Survey, Targets

    pts = tuple((32.0355 + k * 1e-5, 118.8145 - k * 1e-5) for k in range(8))
    frames = [
        encode(Targets(pts, 1.5, -0.25, 90.0), 1),
        encode(Status(32.0, 118.0, 12.5, 32.1, 118.1, 1234, 6, 17, 0.9, 3, 4), 2),
        encode(Survey(4, tuple((k * 1.0, -k * 0.5) for k in range(8))), 3),
        encode(Ack(3, 3, 0), 4),
    ]
    seeds = [b"\x00" + f for f in frames]
    seeds.append(b"\x02\x10\x00\x40\x00" + b"".join(frames))
    seeds.append(b"\x01\x05\x00" + frames[0][:30] + frames[3] + frames[1][:-1])
    return seeds


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--make-corpus":
        import pathlib

        folder = pathlib.Path(sys.argv[2])
        folder.mkdir(parents=True, exist_ok=True)
        for k, seed in enumerate(seed_inputs()):
            (folder / f"seed-{k}").write_bytes(seed)
        print(f"wrote {len(seed_inputs())} seed inputs to {folder}")
        return
    atheris.Setup(sys.argv, check_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
