"""The platform, helicopter and mission panels (thin widgets over ``gcs.console.tables``)."""

from __future__ import annotations

from textual.widgets import Static

from gcs.console.tables import heli_table, mission_table, platform_table
from gcs.console.views import ConsoleView


class PlatformPanel(Static):
    def show(self, view: ConsoleView) -> None:
        self.update(platform_table(view))


class HeliPanel(Static):
    def show(self, view: ConsoleView) -> None:
        self.update(heli_table(view))


class MissionPanel(Static):
    def show(self, view: ConsoleView) -> None:
        self.update(mission_table(view))
