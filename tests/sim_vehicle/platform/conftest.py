"""Helpers for the platform simulator's tests: decode captures with the real CLI, check shapes."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

from protocol.geodesy import local_offset, ned_to_body
from sim_vehicle.platform.geometry import PlatformGeometry

Decoded = list[dict[str, Any]]


def _decode(data: bytes, tmp_path: Path) -> Decoded:
    capture = tmp_path / "capture.bin"
    capture.write_bytes(data)
    proc = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "decode", str(capture)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    return [json.loads(line) for line in proc.stdout.splitlines()]


@pytest.fixture
def decode_cli(tmp_path: Path) -> Callable[[bytes], Decoded]:
    """Run ``deckhand decode`` on captured bytes; its JSON lines (the summary last)."""
    return lambda data: _decode(data, tmp_path)


def shape_errors_m(targets: Sequence[dict[str, Any]], geometry: PlatformGeometry) -> list[float]:
    """For each TARGETS: the worst distance between a point's offset from point 1, turned into
    the body frame by the frame's own heading, and the same offset in the true geometry."""
    body = geometry.points_body()
    worst = []
    for t in targets:
        (lat1, lon1), heading = t["points"][0], t["heading"]
        err = 0.0
        for k, (lat, lon) in enumerate(t["points"][1:], start=1):
            north, east = local_offset(lat1, lon1, lat, lon)
            fwd, right = ned_to_body(north, east, heading)
            want = (body[k][0] - body[0][0], body[k][1] - body[0][1])
            err = max(err, math.hypot(fwd - want[0], right - want[1]))
        worst.append(err)
    return worst


@pytest.fixture
def shape_errors() -> Callable[[Sequence[dict[str, Any]], PlatformGeometry], list[float]]:
    return shape_errors_m
