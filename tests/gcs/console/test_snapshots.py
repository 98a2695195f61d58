"""Snapshot tests (pytest-textual-snapshot) of the main, survey, help and summary screens at a
fixed simulator state (frozen_state.py: seed 0, fixed clock), at 80x24, 120x40 and 200x60
(test_layout.py reads the same screens back as text at those sizes and 160x48).

Update after a deliberate change with ``pytest tests/gcs/console/test_snapshots.py
--snapshot-update`` and look at the SVGs in __snapshots__/ before committing them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from frozen_state import FrozenBackend, finished, main_views, played, settled, surveyed
from textual import events
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole, make_app

SIZES = [(80, 24), (120, 40), (200, 60)]


def before(app: DeckhandConsole) -> Callable[[Pilot[Any]], Any]:
    """Before the screenshot: every view drawn."""
    return lambda pilot: played(app, pilot)


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_main_screen(snap_compare: Any, size: tuple[int, int]) -> None:
    app = make_app(FrozenBackend(main_views()), refresh_hz=1.0)
    assert snap_compare(app, terminal_size=size, run_before=before(app))


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_survey_screen_review(snap_compare: Any, size: tuple[int, int]) -> None:
    app = make_app(FrozenBackend(main_views(2.0), surveyed()), refresh_hz=1.0)

    async def run_before(pilot: Pilot[Any]) -> None:
        await played(app, pilot)
        await pilot.press("s")
        await settled(app, pilot)

    assert snap_compare(app, terminal_size=size, run_before=run_before)


def test_survey_screen_marking_a_point(snap_compare: Any) -> None:
    survey = surveyed(4)  # the reference and points 1-3 marked; point 4 next
    app = make_app(FrozenBackend(main_views(2.0), survey), refresh_hz=1.0)

    async def run_before(pilot: Pilot[Any]) -> None:
        await played(app, pilot)
        await pilot.press("s")
        await settled(app, pilot)

    assert snap_compare(app, terminal_size=(80, 24), run_before=run_before)


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_help_screen(snap_compare: Any, size: tuple[int, int]) -> None:
    app = make_app(FrozenBackend(main_views(2.0)), refresh_hz=1.0)

    async def run_before(pilot: Pilot[Any]) -> None:
        await played(app, pilot)
        await pilot.press("question_mark")
        await settled(app, pilot)

    assert snap_compare(app, terminal_size=size, run_before=run_before)


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_summary_screen(snap_compare: Any, size: tuple[int, int]) -> None:
    app = make_app(finished(FrozenBackend(main_views())), refresh_hz=1.0)

    async def run_before(pilot: Pilot[Any]) -> None:
        await played(app, pilot)
        await settled(app, pilot)

    assert snap_compare(app, terminal_size=size, run_before=run_before)


async def test_the_command_palette_lists_the_mission_actions_and_the_map() -> None:
    from gcs.console.backend import ACTIONS

    app = make_app(FrozenBackend(main_views(2.0), surveyed(0)), refresh_hz=1.0)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause()
        titles = {c.title for c in app.get_system_commands(app.screen)}
    assert {title for title, _ in ACTIONS.values()} <= titles
    assert {"Survey", "Keys", "Zoom in", "Zoom out", "Centre", "Plots"} <= titles


async def test_help_opens_and_the_mouse_zooms_and_recentres_the_map() -> None:
    from gcs.console.screens.help import HelpScreen
    from gcs.console.widgets.platform_map import PlatformMap

    app = make_app(FrozenBackend(main_views(2.0)), refresh_hz=1.0)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause()
        m = app.main.query_one(PlatformMap)
        zoom = m.zoom
        m.post_message(events.MouseScrollUp(m, 5, 5, 0, 0, 0, False, False, False))
        await pilot.pause()
        zoomed_in = m.zoom
        await pilot.click(PlatformMap)
        on_heli = m.on_heli
        await pilot.press("question_mark")
        help_shown = isinstance(app.screen, HelpScreen)
        await pilot.press("escape")
        help_closed = not isinstance(app.screen, HelpScreen)
    assert zoomed_in == zoom - 1 and on_heli
    assert help_shown and help_closed
