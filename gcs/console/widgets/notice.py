"""The notice line: a notification takes the footer's row for its few seconds, so that it covers
neither the event log nor a panel (Textual's toasts would, at 80x24)."""

from __future__ import annotations

from rich.text import Text
from textual.timer import Timer
from textual.widgets import Footer, Static

STYLES = {"information": "bold", "warning": "bold black on yellow", "error": "bold white on red"}


class Notice(Static):
    """Hidden until ``say``; while shown, its screen's footer is hidden (the same row)."""

    DEFAULT_CSS = "Notice { dock: bottom; height: 1; display: none; padding: 0 1; }"

    def __init__(self) -> None:
        super().__init__(id="notice")
        self._timer: Timer | None = None

    def say(self, message: str, severity: str = "information", timeout: float = 4.0) -> None:
        self.update(Text(message, style=STYLES.get(severity, "bold")))
        self.styles.height = max(1, len(message) // max(1, self.screen.size.width - 2) + 1)
        self._footer(False)
        self.display = True
        if self._timer is not None:
            self._timer.stop()
        self._timer = self.set_timer(timeout, self.clear)

    def clear(self) -> None:
        self.display = False
        self._footer(True)

    def _footer(self, shown: bool) -> None:
        for footer in self.screen.query(Footer):
            footer.display = shown
