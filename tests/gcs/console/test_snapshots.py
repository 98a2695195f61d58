"""Snapshot tests (pytest-textual-snapshot) of the main and survey screens at a fixed simulator
state (frozen_state.py: seed 0, fixed clock), at 80x24 and 160x48.

Update after a deliberate change with ``pytest tests/gcs/console/test_snapshots.py
--snapshot-update`` and look at the SVGs in __snapshots__/ before committing them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from frozen_state import FrozenBackend, main_views, surveyed
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole, make_app

SIZES = [(80, 24), (160, 48)]


def played(app: DeckhandConsole) -> Callable[[Pilot[Any]], Any]:
    """Before the screenshot: every view drawn (the app's own timer may draw some too)."""

    async def run_before(pilot: Pilot[Any]) -> None:
        backend = app.backend
        assert isinstance(backend, FrozenBackend)
        await pilot.pause()
        while not backend.exhausted:
            app.tick()
        app.tick()
        await pilot.pause()

    return run_before


async def settled(app: DeckhandConsole, pilot: Pilot[Any]) -> None:
    """Draw again once the new screen is laid out (its drawing depends on its size)."""
    for _ in range(3):
        await pilot.pause()
        app.tick()
    await pilot.pause()


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_main_screen(snap_compare: Any, size: tuple[int, int]) -> None:
    app = make_app(FrozenBackend(main_views()), refresh_hz=1.0)
    assert snap_compare(app, terminal_size=size, run_before=played(app))


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_survey_screen_review(snap_compare: Any, size: tuple[int, int]) -> None:
    app = make_app(FrozenBackend(main_views(2.0), surveyed()), refresh_hz=1.0)

    async def run_before(pilot: Pilot[Any]) -> None:
        await played(app)(pilot)
        await pilot.press("s")
        await settled(app, pilot)

    assert snap_compare(app, terminal_size=size, run_before=run_before)


def test_survey_screen_marking_a_point(snap_compare: Any) -> None:
    survey = surveyed(4)  # the reference and points 1-3 marked; point 4 next
    app = make_app(FrozenBackend(main_views(2.0), survey), refresh_hz=1.0)

    async def run_before(pilot: Pilot[Any]) -> None:
        await played(app)(pilot)
        await pilot.press("s")
        await settled(app, pilot)

    assert snap_compare(app, terminal_size=(80, 24), run_before=run_before)
