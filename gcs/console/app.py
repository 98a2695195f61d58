"""The deckhand operator console: the station's view and the operator's hands, in a terminal.

Quitting (``q``, ``ctrl+q``, the palette's Quit) with the helicopter flying asks first
(``QuitScreen``): hold, return or land hands it to the autopilot and waits for its answer
before the app exits; keep running headless exits with ``headless`` set, and the caller runs
the bridge on. ``farewell`` is the one line the caller prints after the app has gone.
``signalled(action)`` (the CLI's SIGTERM) hands a flying helicopter to ``action`` unasked.
When the mission ends the console stays: it shows the summary (``SummaryScreen``: the report's
figures and the whole event log) until the operator quits; Esc goes back to the main screen
and ``e`` to the summary again.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from textual.app import App, SystemCommand
from textual.binding import Binding
from textual.notifications import SeverityLevel
from textual.screen import Screen

from gcs.console.backend import ACTIONS, ConsoleBackend
from gcs.console.screens.confirm import ConfirmScreen
from gcs.console.screens.help import HelpScreen
from gcs.console.screens.main import MainScreen
from gcs.console.screens.quit import QuitScreen
from gcs.console.screens.summary import SummaryScreen
from gcs.console.widgets.notice import Notice
from gcs.console.widgets.platform_map import PlatformMap


class DeckhandConsole(App[int]):
    """Pulls a view from its backend ``refresh_hz`` times a second and draws it."""

    CSS_PATH = "console.tcss"
    TITLE = "deckhand"
    BINDINGS = [
        Binding("question_mark", "help", "Help"),
        Binding("s", "survey", "Survey"),
        Binding("m", "mission('mission.start')", "Start"),
        Binding("p", "mission('mission.pause')", "Pause"),
        Binding("r", "mission('mission.resume')", "Resume"),
        Binding("k", "mission('mission.skip')", "Skip", show=False),
        Binding("a", "mission('mission.abort')", "Abort"),
        Binding("A", "mission('vehicle.arm')", "Arm", show=False),
        Binding("D", "mission('vehicle.disarm')", "Disarm", show=False),
        Binding("ctrl+r", "mission('recording.toggle')", "Rec"),
        Binding("plus,equals_sign", "zoom(-1)", "Zoom in", show=False),
        Binding("minus", "zoom(1)", "Zoom out", show=False),
        Binding("c", "centre", "Centre", show=False),
        Binding("g", "plots", "Plots", show=False),
        Binding("e", "summary", "Summary", show=False),
        Binding("q", "quit", "Quit"),
    ]

    def __init__(self, backend: ConsoleBackend, refresh_hz: float = 10.0) -> None:
        super().__init__()
        self.backend = backend
        self.refresh_hz = refresh_hz
        self.frames = 0
        self.last_result = ""
        #: The operator chose to keep the bridge running without the console.
        self.headless = False
        #: What became of the helicopter, one line for after the app has gone ("" when
        #: nothing needed saying).
        self.farewell = ""
        self._leaving = False
        #: The mission's report, once it has ended and its summary was shown.
        self.summary: dict[str, Any] | None = None

    def on_mount(self) -> None:
        self.push_screen(MainScreen())
        self.set_interval(1.0 / self.refresh_hz, self.tick)

    def tick(self) -> None:
        """Draw the latest view on whatever screen shows one; at the mission's end, once, the
        summary."""
        view = self.backend.view()
        for screen in self.screen_stack:
            show = getattr(screen, "show", None)
            if show is not None:
                show(view)
        self.frames += 1
        if self.summary is None:
            self._summarise()

    def _summarise(self) -> None:
        summary = getattr(self.backend, "summary", None)
        report = summary() if summary is not None else None
        if report is None:
            return
        self.summary = report
        self.push_screen(SummaryScreen(report, list(getattr(self.backend, "log_lines", ()))))

    def action_summary(self) -> None:
        """The summary again (after Esc), once the mission has ended."""
        if self.summary is None:
            self.notify("No summary yet: the mission has not ended", timeout=3)
        elif not isinstance(self.screen, SummaryScreen):
            events = list(getattr(self.backend, "log_lines", ()))
            self.push_screen(SummaryScreen(self.summary, events))

    def check_action(self, action: str, _parameters: tuple[object, ...]) -> bool | None:
        """The app's keys that apply on the current screen (a screen's ``APP_ACTIONS``; all on
        the main screen): the others are left out of its footer and do nothing there."""
        try:
            allowed = getattr(self.screen, "APP_ACTIONS", None)
        except Exception:  # no screen yet
            return True
        return allowed is None or action in allowed

    def notify(
        self,
        message: str,
        *,
        title: str = "",
        severity: SeverityLevel = "information",
        timeout: float | None = None,
        markup: bool = True,
    ) -> None:
        """On a screen with a notice line, the message takes the footer's row for ``timeout``
        seconds; elsewhere (the modal boxes) it is Textual's toast."""
        try:
            line = self.screen.query_one(Notice)
        except Exception:
            line = None
        if line is None:
            super().notify(message, title=title, severity=severity, timeout=timeout, markup=markup)
            return
        line.say(message, severity, 4.0 if timeout is None else timeout)

    @property
    def main(self) -> MainScreen:
        return next(s for s in self.screen_stack if isinstance(s, MainScreen))

    def act(self, action: str) -> None:
        """Carry out an action now and tell the operator what happened."""
        self.last_result = self.backend.act(action)
        self.notify(self.last_result, timeout=4)

    def action_mission(self, action: str) -> None:
        title, moves = ACTIONS[action]
        if not moves:
            self.act(action)
            return

        def answered(yes: bool | None) -> None:
            if yes:
                self.act(action)
            else:
                self.notify(f"{title}: cancelled", timeout=2)

        self.push_screen(ConfirmScreen(f"{title}?"), answered)

    async def action_quit(self) -> None:
        """Quit; with the helicopter flying, ask first what becomes of it."""
        if self._leaving or isinstance(self.screen, QuitScreen):
            return
        flight = getattr(self.backend, "flight", None)
        why = flight.airborne() if flight is not None else None
        if why is None:
            self.exit()
            return
        self.push_screen(QuitScreen(why), self._quit_answered)

    def _quit_answered(self, choice: str | None) -> None:
        if choice is None:
            self.notify("Quit: cancelled, the console stays", timeout=2)
            return
        self._leaving = True
        if choice == "headless":
            self.headless = True
            self.farewell = "console closed: the bridge runs on headless until SIGTERM or ctrl+c"
            self.exit()
            return
        self.notify(f"Handing the helicopter to the autopilot: {choice}...", timeout=10)
        self.run_worker(self._hand_over(choice), group="quit", exit_on_error=False)

    def signalled(self, action: str) -> None:
        """SIGTERM: no one to ask, so a flying helicopter goes to ``action`` before the exit."""
        if self._leaving:
            return
        self._leaving = True
        flight = getattr(self.backend, "flight", None)
        if flight is None or flight.airborne() is None:
            self.exit()
            return
        self.run_worker(self._hand_over(action), group="quit", exit_on_error=False)

    async def _hand_over(self, action: str) -> None:
        flight = self.backend.flight  # type: ignore[attr-defined]
        try:
            self.farewell = await flight.hand_over(action)
        except Exception as e:  # still quit, and say so: the operator asked to leave
            self.farewell = f"{action}: the hand-over failed: {e}"
        self.exit()

    def action_help(self) -> None:
        self.push_screen(HelpScreen())

    def action_survey(self) -> None:
        from gcs.console.screens.survey import SurveyScreen

        survey = getattr(self.backend, "survey", None)
        if survey is None:
            self.notify("No survey here: the platform link is not open", severity="warning")
            return
        refused = survey.refusal()
        if refused is not None:
            self.last_result = refused
            self.notify(refused, severity="error", timeout=6)
            return
        self.push_screen(SurveyScreen(survey))

    def action_zoom(self, step: int) -> None:
        m = self.main.query_one(PlatformMap)
        if step < 0:
            m.zoom_in()
        else:
            m.zoom_out()

    def action_centre(self) -> None:
        self.main.query_one(PlatformMap).toggle_centre()

    def action_plots(self) -> None:
        main = self.main
        shown = main.query_one("#plots").display
        main.set_class(not shown, "plots-shown")
        main.set_class(shown, "plots-hidden")

    def get_system_commands(self, screen: Screen[object]) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        for action, (title, _) in ACTIONS.items():
            yield SystemCommand(
                title, f"deckhand: {action}", lambda a=action: self.action_mission(a)
            )
        yield SystemCommand("Survey", "Survey the bucket points", self.action_survey)
        yield SystemCommand("Keys", "The key bindings (?)", self.action_help)
        yield SystemCommand("Zoom in", "Map: zoom in (+)", lambda: self.action_zoom(-1))
        yield SystemCommand("Zoom out", "Map: zoom out (-)", lambda: self.action_zoom(1))
        yield SystemCommand("Centre", "Map: platform or helicopter (c)", self.action_centre)
        yield SystemCommand("Plots", "Show or hide the time-history plots (g)", self.action_plots)
        yield SystemCommand("Summary", "The mission summary, once ended (e)", self.action_summary)


def make_app(backend: ConsoleBackend, refresh_hz: float = 10.0) -> DeckhandConsole:
    """The console over a backend: shared by the CLI, the tests and the snapshot tests."""
    return DeckhandConsole(backend, refresh_hz)
