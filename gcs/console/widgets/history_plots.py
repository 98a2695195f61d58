"""Time-history curves, like the original tool's: platform speed and heading, the helicopter's
tracking error and height, over a scrolling window. The heading is unwrapped (a turn through
north is a continuous curve, its axis may read 350 to 370) instead of drawn 0-360 with a
vertical line at each crossing."""

from __future__ import annotations

from collections import deque

from textual.app import ComposeResult
from textual.containers import Grid
from textual.widget import Widget
from textual_plot import HiResMode, PlotWidget

from gcs.console.views import ConsoleView

SAMPLE_PERIOD_S = 0.2
REDRAW_PERIOD_S = 1.0

#: (id, title, colour, value from a view)
SERIES = (
    ("speed", "platform speed m/s", "green"),
    ("heading", "platform heading °", "yellow"),
    ("error", "tracking error m", "red"),
    ("height", "heli height m", "cyan"),
)
#: The least span of each plot's y axis, so that noise is not blown up to full height.
MIN_SPAN = {"speed": 1.0, "heading": 20.0, "error": 0.2, "height": 2.0}


def y_limits(key: str, values: list[float]) -> tuple[float, float] | None:
    """The y range: the values' own, widened to at least ``MIN_SPAN`` around their middle."""
    finite = [v for v in values if v == v]
    if not finite:
        return None
    lo, hi = min(finite), max(finite)
    half = max(hi - lo, MIN_SPAN[key]) / 2 * 1.1
    mid = (lo + hi) / 2
    return mid - half, mid + half


def unwrap_deg(previous: float | None, heading_deg: float) -> float:
    """The heading nearest ``previous`` (unwrapped: 359 then 1 is 361, not a jump back)."""
    if previous is None or previous != previous:
        return heading_deg % 360.0
    return previous + ((heading_deg - previous + 180.0) % 360.0 - 180.0)


def recentred_deg(values: list[float]) -> list[float]:
    """Unwrapped headings shifted by whole turns so that their middle lies in 0-360."""
    finite = [v for v in values if v == v]
    if not finite:
        return values
    turns = ((min(finite) + max(finite)) / 2 // 360.0) * 360.0
    return [v - turns for v in values]


def _values(view: ConsoleView) -> dict[str, float | None]:
    return {
        "speed": view.platform.speed_m_s if view.platform.points else None,
        "heading": view.platform.heading_deg if view.platform.points else None,
        "error": view.mission.tracking_error_m,
        "height": view.heli.rel_alt_m,
    }


class HistoryPlots(Widget):
    """Four small plots sampled at 5 Hz over the last ``window_s`` seconds."""

    def __init__(self, window_s: float = 120.0, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.window_s = window_s
        self._t: deque[float] = deque()
        self._v: dict[str, deque[float]] = {k: deque() for k, _, _ in SERIES}
        self._last_sample = float("-inf")
        self._last_draw = float("-inf")

    def compose(self) -> ComposeResult:
        with Grid(id="plots-grid"):
            for key, _, _ in SERIES:
                yield PlotWidget(id=f"plot-{key}", allow_pan_and_zoom=False)

    def on_mount(self) -> None:
        for key, title, _ in SERIES:
            plot = self.query_one(f"#plot-{key}", PlotWidget)
            plot.set_ylabel(title)
            plot.can_focus = False
            plot.margin_top, plot.margin_bottom = 1, 2  # the title; the x ticks: more curve
            # three x ticks (seconds ago) are readable at any width; more overlap when narrow
            plot.set_xticks([-self.window_s, -self.window_s / 2, 0.0])

    def show(self, view: ConsoleView) -> None:
        now = view.now
        if now - self._last_sample >= SAMPLE_PERIOD_S:
            self._last_sample = now
            self._t.append(now)
            for key, value in _values(view).items():
                if key == "heading" and value is not None:
                    last = self._v[key][-1] if self._v[key] else None
                    value = unwrap_deg(last, value)
                self._v[key].append(float("nan") if value is None else value)
            while self._t and self._t[0] < now - self.window_s:
                self._t.popleft()
                for series in self._v.values():
                    series.popleft()
        if now - self._last_draw >= REDRAW_PERIOD_S and self.display:
            self._last_draw = now
            self._draw(now)

    def series(self, key: str) -> list[float]:
        """The values plotted for ``key``; the heading unwrapped (no jump at 0/360)."""
        values = list(self._v[key])
        return recentred_deg(values) if key == "heading" else values

    def _draw(self, now: float) -> None:
        t = [x - now for x in self._t]
        for key, _, colour in SERIES:
            plot = self.query_one(f"#plot-{key}", PlotWidget)
            plot.clear()
            values = self.series(key)
            limits = y_limits(key, values)
            if t and limits is not None:
                plot.plot(t, values, line_style=colour, hires_mode=HiResMode.BRAILLE)
                plot.set_xlimits(-self.window_s, 0.0)
                plot.set_ylimits(*limits)
