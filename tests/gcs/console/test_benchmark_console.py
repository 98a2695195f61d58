"""benchmarks/console.py --seconds 2 runs and prints both figures (speed is not asserted)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[3] / "benchmarks" / "console.py"


@pytest.mark.timeout(120)
def test_short_console_benchmark_prints_cpu_and_refresh_rate() -> None:
    run = subprocess.run(
        [sys.executable, str(SCRIPT), "--seconds", "2"], capture_output=True, text=True, timeout=110
    )
    assert run.returncode == 0, run.stderr
    for row in ("whole process with the console", "without it", "the console's own share",
                "console ticks", "screen updates"):  # fmt: skip
        assert row in run.stdout
    assert "keys at 20 Hz" in run.stdout
