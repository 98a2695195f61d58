"""benchmarks/decode.py --quick runs and reports every row and ratio (speed is not asserted)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "decode.py"


def test_quick_benchmark_runs() -> None:
    run = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick"], capture_output=True, text=True, timeout=240
    )
    assert run.returncode == 0, run.stderr
    for row in ["pymavlink parse_buffer", "deckhand Decoder", "deckhand decode_capture"]:
        assert row in run.stdout
    assert "Decoder / pymavlink, 4 KiB chunks" in run.stdout
    assert "decode_capture / pymavlink 4 KiB" in run.stdout
    ratios = [line for line in run.stdout.splitlines() if line.strip().endswith(("met", "x)"))]
    assert len(ratios) == 6
