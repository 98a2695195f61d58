"""Shared fixtures for the whole suite."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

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
