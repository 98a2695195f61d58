"""What the console needs from the system behind it: a view to draw and actions to take.

No Textual here. The live backend runs the station (and the mission, when guidance runs in
the same process); tests can use any object that has these methods.
"""

from __future__ import annotations

from typing import Protocol

from gcs.console.views import ConsoleView

#: Operator actions, by name, with whether they move the helicopter (and so ask first).
ACTIONS: dict[str, tuple[str, bool]] = {
    "mission.start": ("Start the mission", True),
    "mission.pause": ("Pause: hold position", False),
    "mission.resume": ("Resume the mission", True),
    "mission.skip": ("Skip the current bucket", True),
    "mission.abort": ("Abort: return home and land", True),
    "vehicle.arm": ("Arm the helicopter", True),
    "vehicle.disarm": ("Disarm the helicopter", True),
    "recording.toggle": ("Recording on/off", False),
}


class ConsoleBackend(Protocol):
    """The system the console shows and commands."""

    def view(self) -> ConsoleView:
        """The latest state, cheap to call at the refresh rate."""
        ...

    def act(self, action: str) -> str:
        """Carry out an operator action (a key of ACTIONS); returns what happened, one line.

        Every action is stored as an event by the backend.
        """
        ...
