"""The platform, helicopter and mission panels (thin widgets over ``gcs.console.tables``).

``ViewPanel.put`` redraws only what changed: an unchanged table is not drawn again, and a
changed one with as many rows as before is redrawn without a layout pass (the layout of the
whole screen is the costly part of a refresh at 10 Hz).
"""

from __future__ import annotations

from rich.console import Group
from rich.table import Table
from textual.widgets import Static

from gcs.console.tables import heli_table, mission_table, platform_table
from gcs.console.views import ConsoleView


def table_key(table: Table) -> tuple[str, ...]:
    """What a table shows, as text: equal keys draw the same."""
    cells = [str(table.title or "")]
    for column in table.columns:
        cells.extend(str(c) for c in column._cells)
    return tuple(cells)


class ViewPanel(Static):
    """A Static that skips redraws of unchanged content and layouts of same-sized content."""

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self._key: tuple[str, ...] = ()
        self._rows = -1
        self.redraws = 0

    def put(self, renderable: Table | Group, key: tuple[str, ...], rows: int) -> None:
        if key == self._key:
            return
        self.update(renderable, layout=rows != self._rows)
        self._key, self._rows = key, rows
        self.redraws += 1

    def put_table(self, table: Table) -> None:
        self.put(table, table_key(table), table.row_count)


class PlatformPanel(ViewPanel):
    def show(self, view: ConsoleView) -> None:
        self.put_table(platform_table(view))


class HeliPanel(ViewPanel):
    def show(self, view: ConsoleView) -> None:
        self.put_table(heli_table(view))


class MissionPanel(ViewPanel):
    def show(self, view: ConsoleView) -> None:
        self.put_table(mission_table(view))
