"""The map's drawing, pure: a helicopter off the map is an arrow and its distance at the edge."""

from __future__ import annotations

from gcs.console.braille import BrailleCanvas
from gcs.console.mapdraw import draw_map
from gcs.console.views import ConsoleView, HeliView

CENTRE = (52.0, 4.0)
M_PER_DEG_LAT = 111_320.0


def drawn(heli_at: tuple[float, float]) -> list[str]:
    canvas = BrailleCanvas(40, 10)  # 80 x 40 dots: 8 x 4 m at 0.1 m a dot
    view = ConsoleView(heli=HeliView(position=heli_at, heading_deg=0.0))
    draw_map(canvas, view, CENTRE, 0.1)
    return canvas.lines()


def test_a_helicopter_on_the_map_is_its_marker() -> None:
    lines = drawn((CENTRE[0] + 1.0 / M_PER_DEG_LAT, CENTRE[1]))  # 1 m north
    assert any("H" in line for line in lines)
    assert not any(" m" in line for line in lines)


def test_a_helicopter_north_of_the_map_is_an_arrow_at_the_top_edge() -> None:
    lines = drawn((CENTRE[0] + 100.0 / M_PER_DEG_LAT, CENTRE[1]))  # 100 m north
    assert "↑H 100 m" in lines[0]
    assert not any("H" in line for line in lines[1:])


def test_a_helicopter_east_of_the_map_is_an_arrow_at_the_right_edge() -> None:
    lines = drawn((CENTRE[0], CENTRE[1] + 0.0005))  # about 34 m east
    row = next(line for line in lines if "→H" in line)
    assert "→H 34 m" in row and row.index("→H") >= 40 - len("→H 34 m") - 1  # at the edge
