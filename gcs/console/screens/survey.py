"""The guided survey screen: still check, reference, eight points, review, save, upload."""

from __future__ import annotations

from typing import Protocol

from rich.table import Table
from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.css.query import NoMatches
from textual.screen import Screen
from textual.widgets import Footer, ProgressBar, Static

from gcs.console.braille import BrailleCanvas
from gcs.console.views import ConsoleView
from gcs.console.widgets.notice import Notice
from gcs.survey.workflow import STEPS, SurveyWorkflow


class SurveyBackend(Protocol):
    """What the screen needs beyond the workflow: time, saving and sending."""

    workflow: SurveyWorkflow

    def now(self) -> float: ...

    def save(self) -> str: ...

    def pump(self) -> None: ...

    def refusal(self) -> str | None:
        """Why no survey may start or go on now (one line), or None."""
        ...


def steps_table(wf: SurveyWorkflow) -> Table:
    """Each step with its state: done (with spread and warnings), current, or to do."""
    t = Table.grid(padding=(0, 1))
    t.add_column(width=2)
    t.add_column(no_wrap=True)
    current = STEPS.index(wf.step)
    for i, step in enumerate(STEPS):
        target = 0 if step == "reference" else int(step[6:]) if step.startswith("point") else None
        mark = wf.marks.get(target) if target is not None else None
        if mark is not None:
            warn = wf.warnings.get(target or 0, [])
            label = Text(f"{step}  ±{mark.spread_m * 100:.1f} cm", style="yellow" if warn else "")
            t.add_row(Text("✓", style="green"), label)
        elif i == current:
            t.add_row(Text("▶", style="bold cyan"), Text(step, style="bold cyan"))
        elif i < current:
            t.add_row(Text("✓", style="green"), Text(step))
        else:
            t.add_row("", Text(step, style="dim"))
    return t


def offsets_table(wf: SurveyWorkflow) -> Table:
    t = Table(title="body offsets from the antenna", box=None, padding=(0, 1))
    for col in ("point", "forward m", "right m", "spread cm"):
        t.add_column(col, justify="right", no_wrap=True)
    t.add_column("notes", justify="left", overflow="fold")  # a long warning wraps, never cut
    for i, (f, r) in enumerate(wf.offsets or (), start=1):
        mark = wf.marks[i]
        notes = "; ".join(wf.warnings.get(i, []))
        t.add_row(
            str(i),
            f"{f:+.3f}",
            f"{r:+.3f}",
            f"{mark.spread_m * 100:.1f}",
            Text(notes, style="yellow"),
        )
    return t


def offsets_drawing(wf: SurveyWorkflow, cols: int, rows: int) -> Text:
    """The offsets drawn in the body frame: forward up, right to the right, antenna at +."""
    canvas = BrailleCanvas(cols, rows)
    offsets = wf.offsets or ()
    span = max([abs(v) for o in offsets for v in o] + [1.0]) * 1.15
    k = min(canvas.width / 2, canvas.height / 2) / span
    cx, cy = canvas.width / 2, canvas.height / 2
    canvas.text(cx, cy, "+", "magenta")
    for i, (f, r) in enumerate(offsets, start=1):
        x, y = cx + r * k, cy - f * k
        canvas.text(x, y, str(i), "bold red" if i <= 4 else "bold green")
    out = Text()
    for row in canvas.runs():
        for text, style in row:
            out.append(text, style=style or None)
        out.append("\n")
    return out


#: The status line's labels: full, and abbreviated for the compact layout (below 120 x 40).
WIDE_STATUS = "platform speed {speed}   fix type {fix}   survey id {id}"
NARROW_STATUS = "speed {speed}  fix {fix}  survey {id}"


class SurveyScreen(Screen[None]):
    """Drives a ``SurveyWorkflow`` from the keyboard; redraws on each console tick."""

    #: Of the app's keys only these apply here (the mission's wait for the main screen).
    APP_ACTIONS = frozenset({"help", "quit"})

    BINDINGS = [
        Binding("enter", "next", "Next / mark"),
        Binding("w", "save", "Save"),
        Binding("u", "upload", "Upload"),
        Binding("escape", "leave", "Back"),
    ]

    def __init__(self, backend: SurveyBackend) -> None:
        super().__init__()
        self.backend = backend

    @property
    def wf(self) -> SurveyWorkflow:
        return self.backend.workflow

    def compose(self) -> ComposeResult:
        with Horizontal():
            yield Static(id="survey-steps")
            with Vertical(id="survey-right"):
                yield Static(id="survey-status")
                yield ProgressBar(total=1.0, show_eta=False, id="survey-progress")
                yield Static(id="survey-offsets")
        yield Footer(compact=True)
        yield Notice()

    def on_resize(self) -> None:
        w, h = self.app.size
        self.set_class(w < 120 or h < 40, "compact")

    def show(self, view: ConsoleView) -> None:
        refused = self.backend.refusal()
        if refused is not None:  # the helicopter took off meanwhile: stop here
            if self.is_current:
                self.app.notify(refused, severity="error", timeout=6)
                self.app.pop_screen()
            return
        self.backend.pump()
        try:
            self._draw()
        except NoMatches:  # being composed or taken down: the next tick draws it
            return

    def _draw(self) -> None:
        wf = self.wf
        now = self.backend.now()
        self.query_one("#survey-steps", Static).update(steps_table(wf))
        speed = "-" if wf.speed_m_s is None else f"{wf.speed_m_s:.2f} m/s"
        fix = wf.last_status.fix_type if wf.last_status is not None else "-"
        status = Text(wf.message + "\n", style="bold")
        labels = NARROW_STATUS if self.has_class("compact") else WIDE_STATUS
        status.append(labels.format(speed=speed, fix=fix, id=wf.survey_id), style="dim")
        self.query_one("#survey-status", Static).update(status)
        self.query_one(ProgressBar).update(progress=wf.progress(now))
        panel = self.query_one("#survey-offsets", Static)
        if wf.offsets is not None:
            size = panel.content_size
            grid = Table.grid()
            grid.add_row(offsets_table(wf))
            grid.add_row(offsets_drawing(wf, max(10, size.width // 2), max(3, size.height - 12)))
            panel.update(grid)

    def action_next(self) -> None:
        wf = self.wf
        if wf.step == "still":
            wf.confirm_still()
        elif wf.target is not None:
            wf.start_mark(self.backend.now())

    def action_save(self) -> None:
        if not self.wf.complete:
            self.app.notify("Mark the reference and all eight points first", severity="warning")
            return
        self.app.notify(self.backend.save())

    def action_upload(self) -> None:
        problems = self.wf.start_upload(self.backend.now())
        if problems:
            self.app.notify("Not uploaded: " + "; ".join(problems), severity="error")
        else:
            self.backend.pump()

    def on_key(self, event: events.Key) -> None:
        """0 (the reference) to 8: mark that one again, from the review."""
        if event.key in "012345678" and len(event.key) == 1 and self.wf.offsets is not None:
            self.wf.redo(int(event.key))
            event.stop()

    def action_leave(self) -> None:
        self.app.pop_screen()
