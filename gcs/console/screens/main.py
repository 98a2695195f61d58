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
from gcs.console.widgets.notice import Notice
from gcs.console.widgets.panels import HeliPanel, MissionPanel, PlatformPanel
from gcs.console.widgets.platform_map import PlatformMap

#: Below either the layout is compact: the full one's side column, plots and six-line event
#: log need 48 rows (at 120 x 40 the mission panel would scroll out of sight).
COMPACT_BELOW = (120, 48)  # columns, rows
#: A compact layout this tall or taller keeps a six-line event log (three below).
TALL_EVENT_LOG_FROM = 30


class MainScreen(Screen[None]):
    """Everything at a glance; the layout turns compact below 120 x 48 (no plots unless ``g``,
    a three-line event log below 30 rows, the mission panel on top of the side column)."""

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
        yield Notice()

    def on_resize(self) -> None:
        w, h = self.app.size
        compact = w < COMPACT_BELOW[0] or h < COMPACT_BELOW[1]
        self.set_class(compact, "compact")
        events = self.query_one(EventLog)
        events.styles.height = None if not compact or h >= TALL_EVENT_LOG_FROM else 3
        # Compact: the mission (its alarms) first, so that it is never scrolled out of view.
        side = self.query_one("#side")
        mission = self.query_one(MissionPanel)
        if compact and side.children[0] is not mission:
            side.move_child(mission, before=0)
        elif not compact and side.children[-1] is not mission:
            side.move_child(mission, after=side.children[-1])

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
