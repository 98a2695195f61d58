"""Shared fixtures for the whole suite."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parent.parent
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


@pytest.fixture
def python_exe() -> str:
    """The interpreter running the tests, for subprocesses."""
    return sys.executable


@pytest.fixture
def pg_url() -> Iterator[str]:
    """A PostgreSQL URL from DECKHAND_TEST_PG_URL; skipped locally without one, fails in CI."""
    url = os.environ.get("DECKHAND_TEST_PG_URL")
    if not url:
        if IN_CI:
            pytest.fail("DECKHAND_TEST_PG_URL is not set in CI: PostgreSQL tests must run")
        pytest.skip("DECKHAND_TEST_PG_URL not set (no PostgreSQL server)")
    yield url


@pytest.fixture
def udp_port() -> int:
    """A loopback UDP port that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[Any]]]:
    """Processes a test starts (it appends them); killed, if still running, after the test."""
    started: list[subprocess.Popen[Any]] = []
    yield started
    for p in started:
        if p.poll() is None:
            p.kill()
        p.wait(timeout=10)


@pytest.fixture
def sim_heli() -> Iterator[Callable[..., subprocess.Popen[bytes]]]:
    """Start ``deckhand sim heli ARGS...`` in a subprocess; stopped after the test."""
    procs: list[subprocess.Popen[bytes]] = []

    def start(*args: str) -> subprocess.Popen[bytes]:
        cmd = [sys.executable, "-m", "gcs.cli", "sim", "heli", *args]
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        procs.append(p)
        return p

    yield start
    for p in procs:
        p.terminate()
        try:
            p.wait(5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
