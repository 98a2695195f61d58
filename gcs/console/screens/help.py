"""The key bindings, on ``?``: a box that scrolls (arrows, PgUp/PgDn, Home/End, the wheel)
when the terminal is shorter than the list (80 x 24)."""

from __future__ import annotations

from rich.table import Table
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

KEYS = (
    ("?", "this help"),
    ("ctrl+p", "command palette"),
    ("s", "survey the bucket points"),
    ("m", "start the mission (asks first)"),
    ("p / r", "pause (hold) / resume"),
    ("k", "skip the current bucket (asks first)"),
    ("a", "abort: return home and land (asks first)"),
    ("A / D", "arm / disarm (asks first)"),
    ("ctrl+r", "recording on/off"),
    ("+ / -", "zoom the map in / out"),
    ("c", "centre the map on the platform / the helicopter"),
    ("g", "show / hide the time-history plots"),
    ("e", "the mission summary (once the mission has ended)"),
    ("wheel / click", "on the map: zoom / switch its centre"),
    ("q", "quit (asks first while the helicopter flies)"),
    ("", ""),
    ("survey screen", ""),
    ("Enter", "platform still: go on / mark the antenna here"),
    ("w / u", "save (new version) / upload to the platform"),
    ("0-8", "in the review: mark the reference (0) or a point again"),
    ("Esc", "back to the main screen"),
)


class HelpScreen(ModalScreen[None]):
    BINDINGS = [Binding("escape,q,question_mark", "dismiss", "Close")]

    def compose(self) -> ComposeResult:
        t = Table(title="deckhand console: keys", box=None, padding=(0, 2))
        t.add_column("key", style="bold cyan", no_wrap=True)
        t.add_column("does")
        for key, what in KEYS:
            t.add_row(key, what)
        with VerticalScroll(id="help-box"):
            yield Static(t)
            yield Static("Esc closes; arrows, PgUp/PgDn and Home/End scroll.", classes="dim")

    def on_mount(self) -> None:
        self.query_one("#help-box").focus()
