"""The layout at every size: each screen rendered (Pilot, the frozen state of the snapshot tests)
at 80x24, 120x40, 160x48 and 200x60 and read back as text. Nothing is cut: no `…`, and the
labels and values the screen carries appear whole on one line; the help scrolls to its last
key at 80x24; a notice takes the footer's row, not the event log's; the heading plot has no
jump at 0/360; at 160x48 and larger the map fills its space."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import pytest
from frozen_state import FrozenBackend, finished, main_views, played, settled, surveyed
from screen_text import screen_lines
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole, make_app
from gcs.console.screens.help import KEYS
from gcs.console.views import ConsoleView, HeliView, MissionView
from gcs.console.widgets.history_plots import HistoryPlots, recentred_deg, unwrap_deg
from gcs.console.widgets.platform_map import PlatformMap

SIZES = [(80, 24), (120, 40), (160, 48), (200, 60)]


def alarmed(views: list[ConsoleView]) -> list[ConsoleView]:
    """The frozen views with the mission waiting and two alarms: the side column's worst case."""
    last = views[-1]
    mission = replace(
        last.mission,
        waiting_for="the platform's targets to be fresh again",
        alarms=("targets missing: 2.4 s", "invalid values on the platform link: 3 messages"),
    )
    return [*views, replace(last, mission=mission)]


async def main_screen(app: DeckhandConsole, pilot: Pilot[Any]) -> None:
    await played(app, pilot)
    await settled(app, pilot)


async def plots(app: DeckhandConsole, pilot: Pilot[Any]) -> None:
    """The plots shown: ``g`` in the compact layout (the full one shows them already)."""
    await played(app, pilot)
    if app.main.has_class("compact"):
        await pilot.press("g")
    await settled(app, pilot)


async def survey(app: DeckhandConsole, pilot: Pilot[Any]) -> None:
    await played(app, pilot)
    await pilot.press("s")
    await settled(app, pilot)


async def help_screen(app: DeckhandConsole, pilot: Pilot[Any]) -> None:
    await played(app, pilot)
    await pilot.press("question_mark")
    await settled(app, pilot)


TARGET = "{:.7f}, {:.7f}"


def main_whole(view: ConsoleView) -> list[str]:
    sp = view.heli.setpoint
    assert sp is not None
    return [
        "● platform", "● vehicle", "● REC sqlite:///deckhand.db", "Mission", "Platform",
        "Helicopter", "transit  bucket 1", "0/4 delivered  tries 1  ◉○○○",
        "latency  0 ms configured",
        "fix      RTK fixed 18 sat hdop 0.7", "GUIDED ARMED hb 0.4s", "height   4.20 m  gs 2.00",
        "bat/gps  87% 22.9 V  RTK fixed 15 sat", "target   " + TARGET.format(*sp),
        "Rotor runup complete", "mission state transit: bucket 1", "q Quit",
    ]  # fmt: skip


SURVEY_WHOLE = ["reference  ±1.4 cm", "point 8  ±1.3 cm", "survey 2", "u Upload", "esc Back"]

SUMMARY_WHOLE = [
    "4/4 delivered  phase done", "rms 0.041 m  p95 0.085 m  max 0.163 m",
    "sent 3184  received 3180  crc 0  gaps 4  invalid 0", "q Quit", "mission state grab",
]  # fmt: skip

#: (name, the app's backend, what is done before reading, what must appear whole)
CASES: dict[str, tuple[Callable[[], FrozenBackend], Any, Callable[[ConsoleView], list[str]]]] = {
    "main": (lambda: FrozenBackend(main_views()), main_screen, main_whole),
    "main-alarms": (
        lambda: FrozenBackend(alarmed(main_views())),
        main_screen,
        lambda v: ["ALARM    targets missing: 2.4 s", "invalid values on the platform", "waiting"],
    ),
    "plots": (lambda: FrozenBackend(main_views()), plots, lambda v: ["platform heading °"]),
    "survey-review": (
        lambda: FrozenBackend(main_views(2.0), surveyed()),
        survey,
        lambda v: [*SURVEY_WHOLE, "Review the offsets", "spread cm", "+6.309"],
    ),
    "survey-marking": (
        lambda: FrozenBackend(main_views(2.0), surveyed(4)),
        survey,
        lambda v: [*SURVEY_WHOLE[:1], "Set the antenna on point 4", "survey 2", "esc Back"],
    ),
    "help": (
        lambda: FrozenBackend(main_views(2.0)),
        help_screen,
        lambda v: ["deckhand console: keys", "command palette", "survey the bucket points"],
    ),
    "summary": (
        lambda: finished(FrozenBackend(main_views())),
        main_screen,
        lambda v: SUMMARY_WHOLE,
    ),
}


def shown(app: DeckhandConsole) -> list[str]:
    return screen_lines(app)


async def until_shown(
    app: DeckhandConsole, pilot: Pilot[Any], condition: Callable[[list[str]], bool]
) -> list[str]:
    """The screen's lines once ``condition`` holds for them (a bounded number of frames)."""
    for _ in range(200):
        lines = shown(app)
        if condition(lines):
            return lines
        await pilot.pause(0.01)
    raise AssertionError("never shown:\n" + "\n".join(shown(app)))


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
@pytest.mark.parametrize("case", list(CASES))
async def test_nothing_is_cut(case: str, size: tuple[int, int]) -> None:
    make_backend, before, whole = CASES[case]
    backend = make_backend()
    app = make_app(backend, refresh_hz=1.0)
    async with app.run_test(size=size) as pilot:
        await before(app, pilot)
        lines = shown(app)
    text = "\n".join(lines)
    assert len(lines) == size[1]
    assert "…" not in text, text
    if case == "survey-review" or case == "survey-marking":
        # the status line in one piece: `survey id 2` (or `survey 2`) never wraps
        assert any("fix 6" in ln and "survey" in ln for ln in lines) or any(
            "fix type 6" in ln and "survey id 2" in ln for ln in lines
        ), text
    for piece in whole(backend.views[-1]):
        if piece in ("survey 2",) and size[0] >= 120:
            piece = "survey id 2"
        assert any(piece in ln for ln in lines), f"{piece!r} not whole at {size}:\n{text}"


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
async def test_the_footers_offer_only_what_applies(size: tuple[int, int]) -> None:
    app = make_app(finished(FrozenBackend(main_views())), refresh_hz=1.0)
    async with app.run_test(size=size) as pilot:
        await main_screen(app, pilot)
        summary_footer = shown(app)[-1]
        await pilot.press("m")  # no mission to start from the summary: nothing happens
        await pilot.pause()
        still_summary = type(app.screen).__name__
        await pilot.press("escape")
        await settled(app, pilot)
        main_footer = shown(app)[-1]
    assert "q Quit" in summary_footer and "esc Main screen" in summary_footer
    for gone in ("Start", "Pause", "Resume", "Abort", "Survey", "Rec"):
        assert gone not in summary_footer
    assert still_summary == "SummaryScreen"
    assert "m Start" in main_footer and "a Abort" in main_footer


async def test_the_survey_footer_fits_80_columns_whole() -> None:
    app = make_app(FrozenBackend(main_views(2.0), surveyed()), refresh_hz=1.0)
    async with app.run_test(size=(80, 24)) as pilot:
        await survey(app, pilot)
        footer = shown(app)[-1]
    assert " ".join(footer.split()) == "⏎ Next / mark w Save u Upload esc Back ? Help q Quit"


async def test_at_80x24_the_help_scrolls_to_its_last_key() -> None:
    last_key, last_does = KEYS[-1]
    app = make_app(FrozenBackend(main_views(2.0)), refresh_hz=1.0)
    async with app.run_test(size=(80, 24)) as pilot:
        await help_screen(app, pilot)
        before = "\n".join(shown(app))
        await pilot.press("end")
        await settled(app, pilot)
        after = "\n".join(shown(app))
        await pilot.press("home")
        await settled(app, pilot)
        back = "\n".join(shown(app))
    assert last_does not in before  # the list is longer than 24 rows
    assert any(last_key in ln and last_does in ln for ln in after.split("\n")), after
    assert "survey screen" in after and "Esc closes" in after
    assert "command palette" in back and last_does not in back


@pytest.mark.parametrize("size", [(80, 24), (120, 40)], ids=lambda s: f"{s[0]}x{s[1]}")
async def test_a_notice_takes_the_footers_row_not_the_event_logs(size: tuple[int, int]) -> None:
    app = make_app(FrozenBackend(main_views()), refresh_hz=1.0)
    async with app.run_test(size=size) as pilot:
        await main_screen(app, pilot)
        quiet = shown(app)
        await pilot.press("e")  # "No summary yet: ..." (a notice)
        noticed = await until_shown(app, pilot, lambda ls: "No summary yet" in ls[-1])
    assert "No summary yet" not in "\n".join(quiet)
    assert "No summary yet: the mission has not ended" in noticed[-1]
    assert noticed[:-1] == quiet[:-1]  # the event log and everything above it unchanged
    assert "mission state transit: bucket 1" in "\n".join(noticed[:-1])


def test_the_heading_unwraps_through_north() -> None:
    headings = [355.0, 357.0, 359.0, 1.0, 3.0, 5.0, 3.0, 359.0, 355.0]
    out: list[float] = []
    for h in headings:
        out.append(unwrap_deg(out[-1] if out else None, h))
    assert out == [355.0, 357.0, 359.0, 361.0, 363.0, 365.0, 363.0, 359.0, 355.0]
    assert recentred_deg([715.0, 721.0]) == [355.0, 361.0]
    assert unwrap_deg(math.nan, 361.0) == 1.0  # after a gap: from the heading itself


async def test_the_heading_plot_has_no_jump_at_north() -> None:
    base = main_views(2.0)[-1]
    views = []
    for k in range(60):  # through north and back: 350 -> 10 -> 331, 1 deg per sample
        hdg = (350.0 + (k if k < 20 else 40 - k)) % 360.0
        views.append(replace(base, now=k * 0.25, platform=replace(base.platform, heading_deg=hdg)))
    app = make_app(FrozenBackend(views), refresh_hz=1.0)
    async with app.run_test(size=(160, 48)) as pilot:
        await played(app, pilot)
        series = app.main.query_one(HistoryPlots).series("heading")
    steps = [abs(b - a) for a, b in itertools.pairwise(series)]
    assert len(series) == 60 and max(steps) <= 1.0 + 1e-9
    assert min(series) == pytest.approx(331.0) and max(series) == pytest.approx(370.0)


@pytest.mark.parametrize("size", [(160, 48), (200, 60)], ids=lambda s: f"{s[0]}x{s[1]}")
async def test_the_map_fills_its_space(size: tuple[int, int]) -> None:
    views = [replace(v, heli=HeliView(), mission=MissionView()) for v in main_views()]
    app = make_app(FrozenBackend(views), refresh_hz=1.0)
    async with app.run_test(size=(80, 24)) as pilot:  # opened small, then made large
        await main_screen(app, pilot)
        await pilot.resize_terminal(*size)
        await settled(app, pilot)
        m = app.main.query_one(PlatformMap)
        await until_shown(app, pilot, lambda ls: m.region.width > size[0] // 2)
        region, middle = m.region, app.main.query_one("#middle").region
        lines = shown(app)
    assert region.width >= 0.65 * size[0] and region.height == middle.height
    assert middle.height >= 0.45 * size[1]
    rows = [ln[region.x : region.right] for ln in lines[region.y : region.bottom - 1]]
    inked = [(r, c) for r, ln in enumerate(rows) for c, ch in enumerate(ln) if ch not in " ⠀"]
    tall = max(r for r, _ in inked) - min(r for r, _ in inked) + 1
    wide = max(c for _, c in inked) - min(c for _, c in inked) + 1
    # the platform (4 x 12.6 m plus its margin) fitted to the map: it fills most of the
    # shorter side (in dots, a cell is 2 x 4 dots), whatever size the map had at first
    assert max(tall * 4 / (len(rows) * 4), wide * 2 / (len(rows) * 4)) >= 0.6, "\n".join(rows)
