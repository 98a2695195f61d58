"""Coverage-guided fuzzing of a running station and pilot (atheris): the demo mission, flying on
the virtual clock, fed the fuzzer's bytes on both links.

    python tests/fuzz/fuzz_station.py -runs=300                  # a bounded run
    python tests/fuzz/fuzz_station.py --make-corpus station-corpus
    python tests/fuzz/fuzz_station.py station-corpus -max_total_time=600

An input is a series of chunks, each ``[head][length][bytes]``: bit 7 of ``head`` picks the link
(0 platform, 1 vehicle), bits 0-5 the wait before it in 20 ms steps. With bit 6 set the bytes
are made into one frame with a valid checksum, so that the fuzzer reaches what lies past the
CRC: on the platform link a TARGETS frame at the platform's true points, point 1 moved by
(int8, int8) decimetres from the first two bytes, the rest of the payload from the next 34
bytes, the sequence number from the one after; on the vehicle link a MAVLink 2 frame: message
``KINDS[byte 0]``, from system byte 1 and component byte 2, the payload the rest (trailing zero
bytes dropped, as MAVLink 2 sends it). Without bit 6 the bytes go in as they are.

``check_one_input`` flies the demo to its first leg, feeds the chunks (``hostile_run``), waits
a second and asserts what tests/integration/test_hostile_inputs.py asserts: nothing raised,
every set-point sent was finite and inside the geofence, the heartbeat went on. The name does
not start with ``test_``: tests/fuzz/test_fuzz.py runs ``check_one_input`` in CI.
"""

from __future__ import annotations

import math
import struct
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "integration"))

if __name__ == "__main__":
    import atheris

    with atheris.instrument_imports(include=["bridge", "protocol"]):
        from hostile_run import Injection, check, platform_frame, run_hostile
        from pymavlink.dialects.v20 import ardupilotmega as mavlink
        from pymavlink.generator.mavcrc import x25crc

        from gcs.demo.run import DemoContext
        from protocol.codec import TARGETS_LAYOUT
else:
    from hostile_run import Injection, check, platform_frame, run_hostile
    from pymavlink.dialects.v20 import ardupilotmega as mavlink
    from pymavlink.generator.mavcrc import x25crc

    from gcs.demo.run import DemoContext
    from protocol.codec import TARGETS_LAYOUT

STEP_S = 0.02
SETTLE_S = 1.0
KINDS = (
    mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_COMMAND_ACK,
    mavlink.MAVLINK_MSG_ID_STATUSTEXT,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
)


def mavlink_frame(data: bytes) -> bytes:
    """A MAVLink 2 frame with a valid CRC: kind, system, component, then the payload."""
    head = data[:3].ljust(3, b"\x00")
    msg_id = KINDS[head[0] % len(KINDS)]
    payload = data[3:258].rstrip(b"\x00") or b"\x00"
    header = struct.pack("<BBBBBB", len(payload), 0, 0, 0, head[1], head[2])
    header += struct.pack("<I", msg_id)[:3]
    crc = x25crc(header + payload)
    crc.accumulate(bytes([mavlink.mavlink_map[msg_id].crc_extra]))
    return b"\xfd" + header + payload + struct.pack("<H", crc.crc)


def targets_near(data: bytes) -> object:
    """A TARGETS frame at the true points, made when it is fed (see the module's text)."""
    raw = data.ljust(37, b"\x00")
    dn_dm, de_dm = struct.unpack_from("<bb", raw)
    rest = struct.unpack_from("<17h", raw, 2)

    def make(ctx: DemoContext) -> bytes:
        lat, lon = ctx.system.platform.sim.point_positions()[0]
        lat1 = lat + dn_dm / 10.0 / 111_320.0
        lon1 = lon + de_dm / 10.0 / (111_320.0 * math.cos(math.radians(lat)))
        return platform_frame(1, TARGETS_LAYOUT.pack(lat1, lon1, *rest), raw[36])

    return make


def split_input(data: bytes) -> list[Injection]:
    """The chunks of one fuzzer input (see the module's text)."""
    out: list[Injection] = []
    k = 0
    while k + 2 <= len(data):
        head, length = data[k], data[k + 1]
        body = data[k + 2 : k + 2 + length]
        k += 2 + length
        link = "vehicle" if head & 0x80 else "platform"
        chunk: object = body
        if head & 0x40:
            chunk = mavlink_frame(body) if link == "vehicle" else targets_near(body)
        out.append(Injection((head & 0x3F) * STEP_S, link, chunk))  # type: ignore[arg-type]
    return out


def check_one_input(data: bytes) -> None:
    check(run_hostile(split_input(data), settle_s=SETTLE_S))


def seed_inputs() -> list[bytes]:
    """Inputs with well-formed frames on both links, genuine-looking and hostile."""
    nan = struct.pack("<d", math.nan)
    frame = platform_frame(1, nan + bytes(42), 7)
    status = platform_frame(2, struct.pack("<ddfddIBBHBB", 1, 2, math.nan, 3, 4, 5, 6, 7, 8, 9, 1))
    hb = bytes([0]) + bytes([2, 1]) + struct.pack("<IBBBBB", 4, 2, 3, 0x81, 4, 3)
    pos = bytes([1, 1, 1]) + struct.pack("<Iiiiihhh", 1, 10, 20, 30, 40, 1, 2, 3)
    near = bytes([3, 0xFD]) + bytes(35)
    return [
        bytes([5, len(frame)]) + frame,
        bytes([1, len(status)]) + status,
        bytes([0xC1, len(hb)]) + hb + bytes([0xC2, len(pos)]) + pos,
        bytes([0x45, len(near)]) + near,
        bytes([0x81, 6]) + b"\xfd\x09\x00\x00\x00\x01",
    ]


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--make-corpus":
        folder = Path(sys.argv[2])
        folder.mkdir(parents=True, exist_ok=True)
        for k, seed in enumerate(seed_inputs()):
            (folder / f"seed-{k}").write_bytes(seed)
        print(f"wrote {len(seed_inputs())} seed inputs to {folder}")
        return
    atheris.Setup(sys.argv, check_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
