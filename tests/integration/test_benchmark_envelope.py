"""benchmarks/envelope.py: its row function, its judgement and its table, on one short case.

The figures are not asserted (they are what the benchmark measures); that a row has them, that
the targets are judged as the issue states them, and that the pool and the table work are.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "envelope.py"


@pytest.fixture(scope="module")
def envelope() -> ModuleType:
    spec = importlib.util.spec_from_file_location("envelope_benchmark", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # the pool's workers unpickle its Case by this name
    spec.loader.exec_module(module)
    return module


@pytest.mark.timeout(120)
def test_one_short_case_through_the_pool_makes_a_row_and_a_table(
    envelope: ModuleType, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "rows.json"
    argv = ["--course", "loop", "--speed", "2.5", "--radio", "lat100", "--flavor", "px4",
            "--seed", "1", "--duration", "30", "--workers", "1", "--json", str(out)]  # fmt: skip
    assert envelope.main(argv) == 1  # 30 s deliver nothing: the target is missed
    (row,) = json.loads(out.read_text())
    assert row["course"] == "loop" and row["speed_m_s"] == 2.5 and row["flavor"] == "px4"
    assert row["envelope"] is True and row["turn_deg_s"] == pytest.approx(9.5, abs=0.1)
    # the GPS's 50 ms and the radio's 100 ms: the frame's time on the line is the baud's
    assert row["latency_truth_s"] == pytest.approx(0.05 + 0.1, abs=1e-4)
    assert row["delivered"] == 0 and row["dropped"] == [] and row["ended"] == "duration"
    assert 25 <= row["mission_s"] <= 31
    assert "-4 buckets" in row["misses"][0]
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("| course |") and printed[2].startswith("| loop | 2.5 | 9.5 |")
    assert any(line.startswith("runs: 1; in the envelope: 1") for line in printed)


def row(**kw: Any) -> dict[str, Any]:
    base = {"envelope": True, "speed_m_s": 2.0, "delivered": 4, "dropped": [], "phase": "done",
            "rms_m": 0.03, "p95_m": 0.06, "max_m": 0.08, "alarm_episodes": 0,
            "latency_estimate_s": 0.16, "latency_truth_s": 0.1599}  # fmt: skip
    return base | kw


def test_the_targets_are_the_issues(envelope: ModuleType) -> None:
    misses = envelope.misses
    assert misses(row()) == []
    assert misses(row(rms_m=0.06)) == ["rms +1.0 cm"]
    assert misses(row(speed_m_s=3.0, rms_m=0.06, p95_m=0.15)) == []  # 3 m/s: rms < 8 cm only
    assert misses(row(latency_estimate_s=None)) == ["no latency estimate"]
    assert misses(row(latency_estimate_s=0.13)) == ["latency off -30 ms"]
    lost = misses(row(delivered=1, dropped=[2, 3, 4]))
    assert lost == ["3 dropped", "-3 buckets (ended in done)"]
    beyond = row(envelope=False, delivered=0, phase="align")
    assert misses(beyond) == ["0/4, refused without a reason (ended in align)"]
    assert misses(beyond | {"alarm_episodes": 1}) == []  # refused, and an alarm says why
    assert misses(beyond | {"delivered": 4, "dropped": [1]}) == ["1 dropped"]


def test_quick_picks_a_subset_and_axes_can_be_chosen(envelope: ModuleType) -> None:
    quick = envelope.cases(envelope.parser().parse_args(["--quick"]))
    assert len(quick) == 4 * 3 * 3 and {c.speed_m_s for c in quick} == {1.0, 2.0, 3.0}
    full = envelope.cases(envelope.parser().parse_args([]))
    assert len(full) == 4 * 5 * 3 * 2 * 3
    some = envelope.cases(envelope.parser().parse_args(["--course", "circle", "--seed", "4"]))
    assert {c.course for c in some} == {"circle"} and {c.seed for c in some} == {4}
    with pytest.raises(SystemExit):
        envelope.parser().parse_args(["--radio", "noisy"])
