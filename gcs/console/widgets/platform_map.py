"""The top-down vector map in braille, centred on the platform or the helicopter, with zoom."""

from __future__ import annotations

from rich.console import RenderableType
from rich.text import Text
from textual import events
from textual.reactive import reactive
from textual.widget import Widget

from gcs.console.braille import BrailleCanvas
from gcs.console.mapdraw import centre_of, draw_map
from gcs.console.views import ConsoleView
from protocol.geodesy import local_offset

#: The map's scales, about 1.4x apart, so that the fitted one fills most of the map.
ZOOMS_M_PER_DOT = (0.05, 0.07, 0.1, 0.14, 0.2, 0.28, 0.4, 0.56, 0.8, 1.1, 1.6, 2.2, 3.2)
FIT_MARGIN_M = 4.0  # around the bucket points: the areas' corners and the car


class PlatformMap(Widget):
    """Draws the latest view at the current zoom around the chosen centre."""

    zoom = reactive(4, repaint=False)
    on_heli = reactive(False, repaint=False)

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self._view = ConsoleView()
        self._drawn: tuple[object, ...] = ()
        self._text = Text()
        #: The map size the zoom was fitted to; None once the operator has zoomed.
        self._fitted_to: tuple[int, int] | None = (0, 0)

    @property
    def m_per_dot(self) -> float:
        return ZOOMS_M_PER_DOT[self.zoom]

    def show(self, view: ConsoleView) -> None:
        self._view = view
        self.refresh()

    def on_mouse_scroll_up(self, event: events.MouseScrollUp) -> None:
        event.stop()
        self.zoom_in()

    def on_mouse_scroll_down(self, event: events.MouseScrollDown) -> None:
        event.stop()
        self.zoom_out()

    def on_click(self) -> None:
        self.toggle_centre()

    def zoom_in(self) -> None:
        self._fitted_to = None
        self.zoom = max(0, self.zoom - 1)

    def zoom_out(self) -> None:
        self._fitted_to = None
        self.zoom = min(len(ZOOMS_M_PER_DOT) - 1, self.zoom + 1)

    def toggle_centre(self) -> None:
        self.on_heli = not self.on_heli

    def render(self) -> RenderableType:
        key = (self._view, self.zoom, self.on_heli, self.content_size)
        if key != self._drawn:  # Textual may render more often than a view comes
            self._drawn, self._text = key, self._draw()
        return self._text

    def _fit(self, canvas: BrailleCanvas) -> None:
        """Zoom so that all of the platform is on the map and fills most of it: when the
        platform is first seen and whenever the map changes size, until the operator zooms."""
        pts = self._view.platform.points
        size = (canvas.cols, canvas.rows)
        if self._fitted_to is None or self._fitted_to == size or not pts:
            return
        self._fitted_to = size
        lat0, lon0 = pts[0]
        ne = [local_offset(lat0, lon0, lat, lon) for lat, lon in pts]
        span_n = max(n for n, _ in ne) - min(n for n, _ in ne) + FIT_MARGIN_M
        span_e = max(e for _, e in ne) - min(e for _, e in ne) + FIT_MARGIN_M
        # The platform turns: fit its longest side in the map's shorter dimension.
        need = max(span_n, span_e) / min(canvas.width, canvas.height)
        fits = [k for k, m in enumerate(ZOOMS_M_PER_DOT) if m >= need]
        self.set_reactive(PlatformMap.zoom, fits[0] if fits else len(ZOOMS_M_PER_DOT) - 1)

    def _draw(self) -> Text:
        size = self.content_size
        canvas = BrailleCanvas(size.width, max(1, size.height - 1))
        self._fit(canvas)
        centre = centre_of(self._view, self.on_heli)
        if centre is not None:
            draw_map(canvas, self._view, centre, self.m_per_dot)
        out = Text()
        for row in canvas.runs():
            for text, style in row:
                out.append(text, style=style or None)
            out.append("\n")
        scale_m = self.m_per_dot * 2 * 10
        where = "helicopter" if self.on_heli else "platform"
        out.append(f"{where}: 10 cells = {scale_m:g} m", style="dim")
        return out

    # A zoom or centre change is drawn with the next view (at the console's refresh rate), so
    # keys held down or a scrolling wheel do not add frames of their own.
