"""The platform as the helicopter simulator's Deck: true points, true velocity, deck height."""

from __future__ import annotations

import math

from protocol import Decoder, Targets
from protocol.geodesy import local_offset
from sim_vehicle.deck import Deck
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.world import PlatformSim


def _as_deck(deck: Deck) -> Deck:
    return deck  # mypy checks that PlatformSim meets the protocol


def test_deck_gives_true_points_velocity_and_height_not_the_gps_view() -> None:
    sim = PlatformSim(PlatformConfig(gps="gps", seed=2))
    deck = _as_deck(sim)
    dec = Decoder()
    last: Targets | None = None
    for k in range(200 * 10):
        for f in sim.step(k * sim.dt_s):
            for m in dec.feed(f.data):
                if isinstance(m, Targets):
                    last = m
    points = deck.point_positions()
    assert len(points) == 8
    # The true points keep the exact geometry around the true car pose.
    body = sim.geometry.points_body()
    h = sim.car.heading_rad
    n0, e0 = sim.car.centre()
    for (lat, lon), (fwd, right) in zip(points, body, strict=True):
        n, e = local_offset(sim.course.origin_lat_deg, sim.course.origin_lon_deg, lat, lon)
        want_n = n0 + fwd * math.cos(h) - right * math.sin(h)
        want_e = e0 + fwd * math.sin(h) + right * math.cos(h)
        assert math.hypot(n - want_n, e - want_e) < 1e-3
    # Plain GPS puts the broadcast points metres away from the truth.
    assert last is not None
    dn, de = local_offset(points[0][0], points[0][1], *last.points[0])
    assert math.hypot(dn, de) > 0.3
    vn, ve = deck.velocity_ne()
    assert abs(math.hypot(vn, ve) - 2.0) < 0.05
    assert abs(math.atan2(ve, vn) - h) < 0.05  # along the heading, but for the centre's slip
    assert deck.deck_alt_m == sim.geometry.ground_alt_m + sim.geometry.deck_height_m
