"""The latency benchmark's short form runs (as in CI) and prints its figures, not judged."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]


def test_latency_quick_prints_figures() -> None:
    proc = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "latency.py"), "--quick", "-n", "200"],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    print(proc.stdout)
    assert proc.returncode == 0, proc.stderr
    assert "9.90 ms on the wire" in proc.stdout
    figures = re.findall(r"software (?:median|p99)\s+([0-9.]+) ms", proc.stdout)
    assert len(figures) == 2 and all(float(f) > 0.0 for f in figures)
    m = re.search(r"set-points (\d+), lost (\d+)", proc.stdout)
    assert m is not None and int(m.group(1)) + int(m.group(2)) == 200
    assert int(m.group(1)) > 0


def test_latency_refuses_bad_arguments() -> None:
    proc = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "latency.py"), "--rate", "0"],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert proc.returncode == 2 and "error:" in proc.stderr
    assert "Traceback" not in proc.stderr
