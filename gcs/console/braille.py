"""A braille dot canvas: vector drawing in a terminal, 2 x 4 dots per character cell.

Pure and small: plot dots and lines in dot coordinates, each with a colour; render to rows of
(text, style) runs. The map widget draws the platform, the helicopter and its track with it.
"""

from __future__ import annotations

from collections.abc import Iterator

# Dot (dx, dy) within a cell -> braille bit.
_BITS = ((0x01, 0x08), (0x02, 0x10), (0x04, 0x20), (0x40, 0x80))
_BLANK = 0x2800


class BrailleCanvas:
    """A grid of ``cols`` x ``rows`` cells, i.e. ``2*cols`` x ``4*rows`` dots."""

    def __init__(self, cols: int, rows: int) -> None:
        self.cols = max(1, cols)
        self.rows = max(1, rows)
        self._bits = [0] * (self.cols * self.rows)
        self._style: list[str] = [""] * (self.cols * self.rows)
        self._text: dict[int, tuple[str, str]] = {}

    @property
    def width(self) -> int:
        """Width in dots."""
        return self.cols * 2

    @property
    def height(self) -> int:
        """Height in dots."""
        return self.rows * 4

    def dot(self, x: float, y: float, style: str = "") -> None:
        """Set the dot nearest (x, y); dots off the canvas are ignored."""
        xi, yi = round(x), round(y)
        if 0 <= xi < self.width and 0 <= yi < self.height:
            cell = (yi >> 2) * self.cols + (xi >> 1)
            self._bits[cell] |= _BITS[yi & 3][xi & 1]
            if style:
                self._style[cell] = style

    def line(self, x0: float, y0: float, x1: float, y1: float, style: str = "") -> None:
        """A straight line of dots (clipped coarsely: very long lines are skipped)."""
        dx, dy = x1 - x0, y1 - y0
        steps = int(max(abs(dx), abs(dy)))
        if steps > 8 * (self.width + self.height):
            return
        if steps == 0:
            self.dot(x0, y0, style)
            return
        for i in range(steps + 1):
            f = i / steps
            self.dot(x0 + dx * f, y0 + dy * f, style)

    def polygon(self, points: list[tuple[float, float]], style: str = "") -> None:
        """A closed outline through the points."""
        for (xa, ya), (xb, yb) in zip(points, points[1:] + points[:1], strict=True):
            self.line(xa, ya, xb, yb, style)

    def text(self, x: float, y: float, label: str, style: str = "") -> None:
        """A label whose first character sits in the cell holding dot (x, y)."""
        col, row = int(x) >> 1, int(y) >> 2
        for i, ch in enumerate(label):
            if 0 <= col + i < self.cols and 0 <= row < self.rows:
                self._text[row * self.cols + col + i] = (ch, style)

    def runs(self) -> Iterator[list[tuple[str, str]]]:
        """Each row as a list of (text, style) runs with equal styles merged."""
        for r in range(self.rows):
            row: list[tuple[str, str]] = []
            for c in range(self.cols):
                i = r * self.cols + c
                ch, st = self._text.get(i) or (chr(_BLANK + self._bits[i]), self._style[i])
                if row and row[-1][1] == st:
                    row[-1] = (row[-1][0] + ch, st)
                else:
                    row.append((ch, st))
            yield row

    def lines(self) -> list[str]:
        """The canvas as plain strings (for tests)."""
        return ["".join(t for t, _ in row) for row in self.runs()]
