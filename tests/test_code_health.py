"""The code base keeps one meaning for each concept and no dead product code.

Each concept that once had two or three homes has one: the link spec, the heartbeat timeout's
default, the flight-mode table, the silence detector. vulture (at 80% confidence, where it has
no false positives on this tree) finds nothing unused in the product packages.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("protocol", "bridge", "gcs", "sim_vehicle")


def definitions(pattern: str) -> list[str]:
    """``path:line`` of every line of product code that matches ``pattern``."""
    rx = re.compile(pattern)
    found = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            for n, line in enumerate(path.read_text().splitlines(), 1):
                if rx.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{n}")
    return found


@pytest.mark.parametrize(
    ("concept", "pattern"),
    [
        ("the link spec", r"^class LinkSpec\b"),
        # a constant, or a typed field with a number as its default
        (
            "the heartbeat timeout's default",
            r"(?i)^\s*heartbeat_timeout_s?\s*:[^=]*=\s*[0-9]"
            r"|^HEARTBEAT_TIMEOUT_S\b[^=]*=\s*[0-9]",
        ),
        # a literal table (derived views built from it are not tables of their own)
        ("the ArduCopter mode table", r"^\w*ARDU\w*MODES\w*\s*(:[^=]*)?=\s*\{\s*$"),
        ("the PX4 mode table", r"^PX4_\w*(MODE|TABLE)\w*\s*(:[^=]*)?=\s*[({]\s*$"),
        ("the silence detector", r"def _check_silence\b|class \w*Silence\w*"),
    ],
)
def test_one_definition(concept: str, pattern: str) -> None:
    found = definitions(pattern)
    assert len(found) == 1, f"{concept}: {found}"


def test_no_unused_product_code() -> None:
    vulture = shutil.which("vulture")
    if vulture is None:
        pytest.skip("vulture is not installed (pip install -e '.[test]')")
    run = subprocess.run(
        [sys.executable, "-m", "vulture", *PACKAGES, "--min-confidence", "80"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.stdout == "" and run.returncode == 0, run.stdout
