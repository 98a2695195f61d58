"""The main screen: links, map, platform, helicopter, mission, plots and the event log."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.css.query import NoMatches
from textual.screen import Screen
from textual.widgets import Footer

from gcs.console.views import ConsoleView
from gcs.console.widgets.event_log import EventLog
from gcs.console.widgets.history_plots import HistoryPlots
from gcs.console.widgets.link_panel import LinkPanel
from gcs.console.widgets.panels import HeliPanel, MissionPanel, PlatformPanel
from gcs.console.widgets.platform_map import PlatformMap

COMPACT_BELOW = (120, 40)  # columns, rows


class MainScreen(Screen[None]):
    """Everything at a glance; the layout turns compact below 120 x 40."""

    def compose(self) -> ComposeResult:
        yield LinkPanel(id="links")
        with Horizontal(id="middle"):
            yield PlatformMap(id="map")
            with Vertical(id="side"):
                yield PlatformPanel(id="platform")
                yield HeliPanel(id="heli")
                yield MissionPanel(id="mission")
        yield HistoryPlots(id="plots")
        yield EventLog(id="events")
        yield Footer(compact=True)

    def on_resize(self) -> None:
        w, h = self.app.size
        self.set_class(w < COMPACT_BELOW[0] or h < COMPACT_BELOW[1], "compact")

    def show(self, view: ConsoleView) -> None:
        try:
            self._show(view)
        except NoMatches:  # being composed or taken down: the next tick draws it
            return

    def _show(self, view: ConsoleView) -> None:
        self.query_one(LinkPanel).show(view)
        self.query_one(PlatformMap).show(view)
        self.query_one(PlatformPanel).show(view)
        self.query_one(HeliPanel).show(view)
        self.query_one(MissionPanel).show(view)
        self.query_one(HistoryPlots).show(view)
        self.query_one(EventLog).show(view, view.events_total)
