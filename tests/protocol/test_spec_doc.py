"""docs/spec-platform-link.md, the link's contract in the repository, agrees with protocol/.

Its tables are read as a reader would: the message table (ids, names, lengths), each
message's field table (offsets and types, turned into a ``struct`` format), the envelope and
the CRC's check value.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import pytest

from protocol import codec
from protocol.crc import crc16_ccitt_false
from protocol.messages import NAMES, PAYLOAD_LEN

SPEC = (Path(__file__).resolve().parents[2] / "docs" / "spec-platform-link.md").read_text()
CODES = {"float64": "d", "float32": "f", "int16": "h", "uint16": "H", "int32": "i",
         "uint32": "I", "uint8": "B"}  # fmt: skip
LAYOUTS = {"TARGETS": codec.TARGETS_LAYOUT, "STATUS": codec.STATUS_LAYOUT,
           "SURVEY": codec.SURVEY_LAYOUT, "ACK": codec.ACK_LAYOUT}  # fmt: skip


def _section(title: str) -> str:
    start = SPEC.index(title)
    end = SPEC.find("\n#", start + len(title))
    return SPEC[start : end if end > 0 else None]


def _rows(text: str) -> list[list[str]]:
    """A section's table rows as cells, without the header and its rule."""
    lines = [line for line in text.splitlines() if line.startswith("|")]
    body = [line for i, line in enumerate(lines) if not line.startswith("|---")
            and not (i + 1 < len(lines) and lines[i + 1].startswith("|---"))]  # fmt: skip
    return [[c.strip() for c in line.strip("|").split("|")] for line in body]


def _code(spec_type: str) -> str:
    """``float64`` -> ``d``; ``7 x (int16 dlat, int16 dlon)`` -> ``14h``."""
    repeated = re.fullmatch(r"(\d+) x \((\w+) \w+, (\w+) \w+\)", spec_type)
    if repeated:
        n, a, b = repeated.groups()
        assert a == b, spec_type
        return f"{2 * int(n)}{CODES[a]}"
    return CODES[spec_type]


def test_the_message_table_is_protocols() -> None:
    rows = _rows(_section("## Messages"))[:4]
    assert {int(r[0], 16): r[1] for r in rows} == NAMES
    assert {int(r[0], 16): int(r[3]) for r in rows} == PAYLOAD_LEN


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_each_field_table_is_the_codecs_layout(name: str) -> None:
    msg_id = next(i for i, n in NAMES.items() if n == name)
    fields = _rows(_section(f"### 0x{msg_id:02X} {name}"))
    fmt = "<"
    for offset, spec_type, *_ in fields:
        assert int(offset) == struct.calcsize(fmt), f"{name}: offset {offset}"
        fmt += _code(spec_type)
    assert fmt == LAYOUTS[name].format
    assert struct.calcsize(fmt) == PAYLOAD_LEN[msg_id]


def test_the_envelope_and_the_crc_are_the_codecs() -> None:
    envelope = _rows(_section("## Envelope"))
    assert envelope[0][3] == "`0xEB 0x90`" and codec.MAGIC == b"\xeb\x90"
    assert [int(r[0]) for r in envelope[:4]] == [0, 2, 3, 4]  # magic, msg_id, seq, len
    assert codec.HEADER.size == 5
    assert "`0x29B1`" in SPEC and crc16_ccitt_false(b"123456789") == 0x29B1
