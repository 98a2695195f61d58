"""The top-down map: platform, areas, bucket points, helicopter, its target and track.

Pure: draws a ``ConsoleView`` onto a ``BrailleCanvas`` around a centre at a scale. Each area
is drawn as a rectangle round the centroid of its four points, turned with the heading. A
helicopter off the map (on the ground at its take-off point while the platform drives away)
is an arrow and its distance at the map's edge, in its direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs.console.braille import BrailleCanvas
from gcs.console.views import ConsoleView, LatLon
from protocol.geodesy import body_to_ned, flat_earth_offset

GRAB_STYLE = "bold red"
PLACE_STYLE = "bold green"
DONE_STYLE = "dim"
PLACE_STYLES = {"carried": "bold yellow", "delivered": "bold blue", "skipped": "dim"}
HELI_STYLE = "bold cyan"
TARGET_STYLE = "bold yellow"
TRACK_STYLE = "cyan"
CAR_STYLE = "white"
AREA_STYLE = "grey62"


@dataclass(frozen=True, slots=True)
class Geometry:
    """Sizes used for drawing (the platform link does not carry them)."""

    area_length_m: float = 2.4  # along the heading
    area_width_m: float = 1.2
    car_length_m: float = 3.0
    car_width_m: float = 1.8


def centre_of(view: ConsoleView, on_heli: bool) -> LatLon | None:
    """The map centre: the helicopter or the platform (the mean of its points)."""
    if on_heli and view.heli.position is not None:
        return view.heli.position
    pts = view.platform.points
    if pts:
        return (sum(p[0] for p in pts) / len(pts), sum(p[1] for p in pts) / len(pts))
    return view.heli.position or view.platform.antenna


class _Projector:
    def __init__(self, canvas: BrailleCanvas, centre: LatLon, m_per_dot: float) -> None:
        self.c = canvas
        self.centre = centre
        self.k = 1.0 / m_per_dot

    def ne(self, north: float, east: float) -> tuple[float, float]:
        return self.c.width / 2 + east * self.k, self.c.height / 2 - north * self.k

    def ll(self, p: LatLon) -> tuple[float, float]:
        return self.ne(*flat_earth_offset(self.centre[0], self.centre[1], p[0], p[1]))

    def rect(
        self, centre: LatLon, length: float, width: float, heading: float
    ) -> list[tuple[float, float]]:
        n0, e0 = flat_earth_offset(self.centre[0], self.centre[1], centre[0], centre[1])
        out = []
        for f, r in (
            (length / 2, -width / 2),
            (length / 2, width / 2),
            (-length / 2, width / 2),
            (-length / 2, -width / 2),
        ):
            dn, de = body_to_ned(f, r, heading)
            out.append(self.ne(n0 + dn, e0 + de))
        return out


def _mean(points: tuple[LatLon, ...]) -> LatLon:
    return (sum(p[0] for p in points) / len(points), sum(p[1] for p in points) / len(points))


def draw_map(
    canvas: BrailleCanvas,
    view: ConsoleView,
    centre: LatLon,
    m_per_dot: float,
    geometry: Geometry | None = None,
) -> None:
    """Draw everything the view knows onto the canvas."""
    g = geometry or Geometry()
    pr = _Projector(canvas, centre, m_per_dot)
    plat = view.platform
    if len(plat.points) == 8:
        _draw_platform(pr, view, g)
    heli = view.heli
    for a, b in zip(heli.track, heli.track[1:], strict=False):
        canvas.line(*pr.ll(a), *pr.ll(b), TRACK_STYLE)
    if heli.setpoint is not None:
        x, y = pr.ll(heli.setpoint)
        for dx, dy in ((-2, 0), (2, 0), (0, -2), (0, 2)):
            canvas.line(x, y, x + dx, y + dy, TARGET_STYLE)
    if heli.position is not None:
        x, y = pr.ll(heli.position)
        if not (0 <= x < canvas.width and 0 <= y < canvas.height):
            _off_map(canvas, pr, heli.position)
            return
        hdg = math.radians(heli.heading_deg or 0.0)
        canvas.polygon([(x - 2, y - 2), (x + 2, y - 2), (x + 2, y + 2), (x - 2, y + 2)], HELI_STYLE)
        canvas.line(x, y, x + 4 * math.sin(hdg), y - 4 * math.cos(hdg), HELI_STYLE)
        canvas.text(x + 4, y, "H", HELI_STYLE)


def _draw_platform(pr: _Projector, view: ConsoleView, g: Geometry) -> None:
    plat, canvas = view.platform, pr.c
    grab, place = plat.points[:4], plat.points[4:]
    pick_c, drop_c = _mean(grab), _mean(place)
    hdg = plat.heading_deg
    canvas.polygon(pr.rect(pick_c, g.area_length_m, g.area_width_m, hdg), AREA_STYLE)
    canvas.polygon(pr.rect(drop_c, g.area_length_m, g.area_width_m, hdg), AREA_STYLE)
    car_c = ((pick_c[0] + drop_c[0]) / 2, (pick_c[1] + drop_c[1]) / 2)
    canvas.polygon(pr.rect(car_c, g.car_length_m, g.car_width_m, hdg), CAR_STYLE)
    x, y = pr.ll(car_c)
    n, e = body_to_ned(g.car_length_m, 0.0, hdg)
    canvas.line(x, y, x + e * pr.k, y - n * pr.k, CAR_STYLE)
    states = view.mission.buckets
    for i, p in enumerate(plat.points):
        bucket = i % 4
        state = states[bucket] if bucket < len(states) else "waiting"
        # Waiting: grab red, place green; carried: place yellow; delivered: place blue;
        # a grab point whose bucket has left is dimmed.
        if i < 4:
            style = GRAB_STYLE if state == "waiting" else DONE_STYLE
        else:
            style = PLACE_STYLES.get(state, PLACE_STYLE)
        px, py = pr.ll(p)
        canvas.polygon(
            [(px - 1, py - 1), (px + 1, py - 1), (px + 1, py + 1), (px - 1, py + 1)], style
        )
        canvas.dot(px, py, style)
    if plat.antenna is not None:
        canvas.dot(*pr.ll(plat.antenna), "magenta")


#: Arrows by the direction's octant, counted from east anticlockwise.
_ARROWS = "→↗↑↖←↙↓↘"


def _off_map(canvas: BrailleCanvas, pr: _Projector, where: LatLon) -> None:
    """An arrow towards ``where`` and its distance, on the map's edge in its direction."""
    north, east = flat_earth_offset(pr.centre[0], pr.centre[1], where[0], where[1])
    octant = round(math.atan2(north, east) / (math.pi / 4)) % 8
    label = f"{_ARROWS[octant]}H {math.hypot(north, east):.0f} m"
    # where the line from the centre to ``where`` leaves the map, in cells
    x, y = pr.ne(north, east)
    cx, cy = canvas.width / 2, canvas.height / 2
    f = min(
        (cx - 1) / abs(x - cx) if x != cx else math.inf,
        (cy - 1) / abs(y - cy) if y != cy else math.inf,
    )
    col = int(cx + (x - cx) * f) >> 1
    row = int(cy + (y - cy) * f) >> 2
    col = min(max(col - (len(label) if east > 0 else 0), 0), max(canvas.cols - len(label), 0))
    canvas.text(col * 2, min(max(row, 0), canvas.rows - 1) * 4, label, HELI_STYLE)
