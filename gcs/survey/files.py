"""Survey offsets in files: CSV ``point,forward_m,right_m`` or a JSON list of the same objects.

The format follows the file's extension (``.csv`` or ``.json``). ``read_offsets`` checks
everything before anything is used: the header (CSV), eight points numbered 1 to 8 once each,
finite numbers, and that the offsets fit the SURVEY message and the TARGETS deltas' reach
(``protocol.survey.offsets_problems``); a problem is one ``OffsetsFileError`` line naming the
file (and the line). ``write_offsets`` writes floats as Python's shortest repr, so reading the
file back gives exactly the same numbers; it writes a temporary file and renames it, so a
failure leaves no half-written file.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from protocol.survey import offsets_problems

FIELDS = ("point", "forward_m", "right_m")
FORMATS = (".csv", ".json")
Offsets = tuple[tuple[float, float], ...]


class OffsetsFileError(ValueError):
    """A file that does not hold eight usable offsets (one line)."""


def file_format(path: str | Path) -> str:
    """``.csv`` or ``.json`` from the file name; ``OffsetsFileError`` for anything else."""
    ext = Path(path).suffix.lower()
    if ext not in FORMATS:
        raise OffsetsFileError(f"{path}: the file name must end in .csv or .json")
    return ext


def read_offsets(path: str | Path) -> Offsets:
    """The eight (forward_m, right_m) offsets of points 1..8 in the file, checked."""
    ext = file_format(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise OffsetsFileError(f"cannot read {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise OffsetsFileError(f"{path}: not a text file (UTF-8)") from None
    rows = _csv_rows(path, text) if ext == ".csv" else _json_rows(path, text)
    offsets = _checked(path, rows)
    problems = offsets_problems(offsets)
    if problems:
        raise OffsetsFileError(f"{path}: {'; '.join(problems)}")
    return offsets


Row = tuple[str, object, object, object]  # where (line or item), point, forward, right


def _csv_rows(path: str | Path, text: str) -> list[Row]:
    lines = [ln for ln in csv.reader(io.StringIO(text)) if any(c.strip() for c in ln)]
    if not lines:
        raise OffsetsFileError(f"{path}: empty file (expected a header point,forward_m,right_m)")
    header = tuple(c.strip() for c in lines[0])
    if header != FIELDS:
        raise OffsetsFileError(
            f"{path}: the header must be point,forward_m,right_m, got {','.join(header)}"
        )
    rows: list[Row] = []
    for n, cells in enumerate(lines[1:], start=2):
        if len(cells) != 3:
            raise OffsetsFileError(f"{path} row {n}: expected 3 fields, got {len(cells)}")
        rows.append((f"row {n}", *(c.strip() for c in cells)))  # type: ignore[arg-type]
    return rows


def _json_rows(path: str | Path, text: str) -> list[Row]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise OffsetsFileError(f"{path}: not JSON ({e.msg} at line {e.lineno})") from None
    if not isinstance(data, list):
        raise OffsetsFileError(f"{path}: expected a JSON list of {{point, forward_m, right_m}}")
    rows: list[Row] = []
    for i, item in enumerate(data):
        if not isinstance(item, dict) or set(item) != set(FIELDS):
            raise OffsetsFileError(
                f"{path} item {i}: expected an object with keys point, forward_m, right_m"
            )
        rows.append((f"item {i}", item["point"], item["forward_m"], item["right_m"]))
    return rows


def _number(path: str | Path, where: str, name: str, value: object) -> float:
    if isinstance(value, bool):
        raise OffsetsFileError(f"{path} {where}: {name} {value!r} is not a number")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise OffsetsFileError(f"{path} {where}: {name} {value!r} is not a number") from None
    if not math.isfinite(v):
        raise OffsetsFileError(f"{path} {where}: {name} {value!r} is not finite")
    return v


def _point(path: str | Path, where: str, value: object) -> int:
    if isinstance(value, bool) or str(value).strip() not in {str(k) for k in range(1, 9)}:
        raise OffsetsFileError(f"{path} {where}: point must be 1 to 8, got {value!r}")
    return int(str(value))


def _checked(path: str | Path, rows: list[Row]) -> Offsets:
    found: dict[int, tuple[float, float]] = {}
    for where, point, fwd, right in rows:
        k = _point(path, where, point)
        if k in found:
            raise OffsetsFileError(f"{path} {where}: point {k} given twice")
        found[k] = (_number(path, where, "forward_m", fwd), _number(path, where, "right_m", right))
    missing = [str(k) for k in range(1, 9) if k not in found]
    if missing:
        raise OffsetsFileError(f"{path}: eight points 1 to 8 needed, missing {', '.join(missing)}")
    return tuple(found[k] for k in range(1, 9))


def format_offsets(offsets: Sequence[tuple[float, float]], ext: str) -> str:
    """The file's text: CSV with a header, or a JSON list of objects."""
    if ext == ".json":
        items = [
            {"point": k, "forward_m": f, "right_m": r} for k, (f, r) in enumerate(offsets, start=1)
        ]
        return json.dumps(items, indent=2) + "\n"
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(FIELDS)
    for k, (f, r) in enumerate(offsets, start=1):
        writer.writerow((k, repr(f), repr(r)))
    return out.getvalue()


def write_offsets(path: str | Path, offsets: Sequence[tuple[float, float]]) -> None:
    """Write the offsets in the format the name says (all or nothing); ``OSError`` if not."""
    text = format_offsets(offsets, file_format(path))
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent or ".", prefix=f".{target.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)  # mkstemp's 0600 is for the half-written file only
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
