"""The event log: link ups and downs, mission phases, alarms, operator actions, in time order.

New lines are appended (a line longer than the log is wide wraps under its text, the time
column left blank: nothing is cut); when a late one went in before lines already shown (the
backend's ``events_reordered``), the log is drawn again from the view's latest lines."""

from __future__ import annotations

from rich.table import Table
from textual.widgets import RichLog

from gcs.console.views import ConsoleView


class EventLog(RichLog):
    """Appends the events that are new since the last view."""

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id, max_lines=500, wrap=True, markup=False, highlight=False)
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
            self.write(hanging(line))
        self._seen = total_events


#: A line's time stamp and the gap after it (``"    12.5  "``, ``"T+  42.4  "``).
STAMP = 10


def hanging(line: str) -> Table:
    """One event: its time, and its text wrapped in a column of its own."""
    t = Table.grid()
    t.add_column(no_wrap=True, width=min(STAMP, len(line)))
    t.add_column(overflow="fold")
    t.add_row(line[:STAMP], line[STAMP:])
    return t
