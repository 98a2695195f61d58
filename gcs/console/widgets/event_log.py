"""The event log: link ups and downs, mission phases, alarms, operator actions, in time order.

New lines are appended; when a late one went in before lines already shown (the backend's
``events_reordered``), the log is drawn again from the view's latest lines."""

from __future__ import annotations

from textual.widgets import RichLog

from gcs.console.views import ConsoleView


class EventLog(RichLog):
    """Appends the events that are new since the last view."""

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id, max_lines=500, wrap=False, markup=False, highlight=False)
        self._seen = 0
        self._reordered = 0

    def show(self, view: ConsoleView, total_events: int) -> None:
        """``total_events`` counts every event so far; ``view.events`` holds the latest few."""
        new = total_events - self._seen
        if view.events_reordered != self._reordered:
            self._reordered = view.events_reordered
            self.clear()
            new = len(view.events)
        if new <= 0:
            return
        for line in view.events[-min(new, len(view.events)) :]:
            self.write(line)
        self._seen = total_events
