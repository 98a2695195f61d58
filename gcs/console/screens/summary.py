"""The mission summary, when the mission has ended: the report's figures and the full event
log. The console stays open on it; ``q`` quits, Esc goes back to the main screen (the map)."""

from __future__ import annotations

from typing import Any

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import Screen
from textual.widgets import Footer, RichLog, Static

from gcs.console.summary import summary_table
from gcs.console.widgets.notice import Notice


class SummaryScreen(Screen[None]):
    """The report (figures) above the whole event log, scrollable."""

    #: Of the app's keys only these apply here: no mission to start, pause or abort.
    APP_ACTIONS = frozenset({"help", "quit"})

    BINDINGS = [
        Binding("escape", "dismiss", "Main screen"),
        Binding("q", "app.quit", "Quit"),
    ]

    def __init__(self, report: dict[str, Any], events: list[str]) -> None:
        super().__init__()
        self.report = report
        self.events = events

    def compose(self) -> ComposeResult:
        with Vertical(id="summary-top"):
            yield Static(summary_table(self.report), id="summary-figures")
            yield Static("Esc: the main screen   q: quit", classes="dim")
        log = RichLog(id="summary-events", wrap=True, markup=False, highlight=False)
        log.border_title = f"Event log ({len(self.events)} events)"
        yield log
        yield Footer(compact=True)
        yield Notice()

    def on_mount(self) -> None:
        log = self.query_one(RichLog)
        for line in self.events:
            log.write(line)
