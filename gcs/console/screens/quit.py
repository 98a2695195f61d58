"""Asks what becomes of a flying helicopter before the console quits."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Label

#: The answers: the autopilot's safe states, keeping the bridge running, or staying.
CHOICES = ("hold", "return", "land", "headless")


class QuitScreen(ModalScreen[str | None]):
    """Dismisses with ``hold``, ``return``, ``land``, ``headless``, or None (cancel)."""

    BINDINGS = [
        Binding("h", "answer('hold')", "Hold"),
        Binding("r", "answer('return')", "Return"),
        Binding("l", "answer('land')", "Land"),
        Binding("k", "answer('headless')", "Keep running headless"),
        Binding("c,escape", "answer('')", "Cancel"),
    ]

    def __init__(self, why: str) -> None:
        super().__init__()
        self.why = why

    def compose(self) -> ComposeResult:
        with Vertical(id="quit-box"):
            yield Label(f"Quit? {self.why[:1].upper()}{self.why[1:]}.", id="quit-question")
            yield Label(
                "Hold, return or land hands it to the autopilot and then quits; keep running "
                "headless closes the console and the bridge flies on.",
                classes="dim",
            )
            with Horizontal(classes="quit-buttons"):
                yield Button("Hold (h)", variant="primary", id="hold")
                yield Button("Return (r)", variant="warning", id="return")
                yield Button("Land (l)", variant="warning", id="land")
            with Horizontal(classes="quit-buttons"):
                yield Button("Keep running headless (k)", variant="success", id="headless")
                yield Button("Cancel (c)", variant="default", id="cancel")

    def on_button_pressed(self, event: Button.Pressed) -> None:
        self.action_answer(event.button.id or "")

    def action_answer(self, choice: str) -> None:
        self.dismiss(choice if choice in CHOICES else None)
