"""The platform's layout: where the areas, the bucket points and the GPS antenna sit on the car.

All positions are in the platform body frame, metres from the car's centre: ``forward`` along
the heading, ``right`` 90 degrees clockwise from it (SPEC-platform-link.md, "Geometry"). The
defaults follow the original design: a pick-up area and a drop-off area, each 1.2 m x 2.4 m
(2.4 m along the car), centred 6 m to the left and to the right of the car's centre; four grab
points (1-4) in a 2 x 2 grid in the pick-up area and four place points (5-8) in the same grid
in the drop-off area, so that point i+4 is point i moved straight across the car.
"""

from __future__ import annotations

from dataclasses import dataclass

from bridge.rig import ANTENNA_ABOVE_DECK_M, DECK_ABOVE_GROUND_M

BodyXY = tuple[float, float]


@dataclass(frozen=True, slots=True)
class PlatformGeometry:
    """Where everything sits on the car; every length in metres, body frame from the centre."""

    #: Distance between the front and rear axles.
    wheelbase_m: float = 2.5
    #: Pick-up area (points 1-4): centre, length along the car, width across it.
    pickup_centre: BodyXY = (0.0, -6.0)
    #: Drop-off area (points 5-8).
    dropoff_centre: BodyXY = (0.0, 6.0)
    area_length_m: float = 2.4
    area_width_m: float = 1.2
    #: Spacing of the 2 x 2 grid of points inside each area (along, across).
    point_spacing_along_m: float = 1.2
    point_spacing_across_m: float = 0.6
    #: The GPS antenna on its mount.
    antenna: BodyXY = (0.5, 0.0)
    #: Its height above the ground (``bridge.rig``: the bridge's default of antenna over deck).
    antenna_height_m: float = DECK_ABOVE_GROUND_M + ANTENNA_ABOVE_DECK_M
    #: Height of the deck surface the buckets stand on, above the ground.
    deck_height_m: float = DECK_ABOVE_GROUND_M
    #: Ground height above mean sea level at the field.
    ground_alt_m: float = 10.0

    def __post_init__(self) -> None:
        if self.wheelbase_m <= 0:
            raise ValueError(f"wheelbase_m must be positive, got {self.wheelbase_m}")
        if not 0 < self.point_spacing_along_m <= self.area_length_m:
            raise ValueError("point_spacing_along_m must fit inside area_length_m")
        if not 0 < self.point_spacing_across_m <= self.area_width_m:
            raise ValueError("point_spacing_across_m must fit inside area_width_m")

    def _grid(self, centre: BodyXY, outer_sign: float) -> tuple[BodyXY, ...]:
        """Front-outer, front-inner, rear-outer, rear-inner points of an area."""
        half_f = self.point_spacing_along_m / 2.0
        half_r = self.point_spacing_across_m / 2.0
        cf, cr = centre
        return (
            (cf + half_f, cr + outer_sign * half_r),
            (cf + half_f, cr - outer_sign * half_r),
            (cf - half_f, cr + outer_sign * half_r),
            (cf - half_f, cr - outer_sign * half_r),
        )

    def points_body(self) -> tuple[BodyXY, ...]:
        """Bucket points 1..8 (forward_m, right_m) from the car's centre.

        The drop-off grid is the pick-up grid shifted across the car (not mirrored), so the
        cargo of point i goes straight across to point i+4.
        """
        pick = self._grid(self.pickup_centre, -1.0)
        shift_f = self.dropoff_centre[0] - self.pickup_centre[0]
        shift_r = self.dropoff_centre[1] - self.pickup_centre[1]
        return pick + tuple((f + shift_f, r + shift_r) for f, r in pick)

    def survey_offsets(self) -> tuple[BodyXY, ...]:
        """The true body offsets of points 1..8 from the antenna: what a perfect survey finds."""
        af, ar = self.antenna
        return tuple((f - af, r - ar) for f, r in self.points_body())

    @property
    def deck_alt_m(self) -> float:
        """Deck surface above mean sea level."""
        return self.ground_alt_m + self.deck_height_m

    @property
    def antenna_alt_m(self) -> float:
        """The antenna on its mount, above mean sea level."""
        return self.ground_alt_m + self.antenna_height_m
