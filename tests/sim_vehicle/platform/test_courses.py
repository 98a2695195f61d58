"""Courses' turn rates, waypoint corners with their own radius, and the example field loop."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import CourseError, build_course
from sim_vehicle.platform.path import Follower
from sim_vehicle.platform.world import PlatformSim

FIELD_LOOP = Path(__file__).resolve().parents[3] / "examples" / "field-loop.csv"


def test_turn_rate_is_speed_over_the_tightest_radius() -> None:
    assert build_course("circle").max_turn_rate_deg_s(2.0) == pytest.approx(
        math.degrees(2.0 / 15.0)
    )
    assert build_course("figure8").max_turn_rate_deg_s(3.0) == pytest.approx(
        math.degrees(3.0 / 10.0)
    )
    assert build_course("line").max_turn_rate_deg_s(1.0) == pytest.approx(math.degrees(1 / 6))


def test_a_radius_column_gives_each_corner_its_own_arc(tmp_path: Path) -> None:
    square = [(0, 0), (60, 0), (60, 60), (0, 60)]
    plain = tmp_path / "plain.csv"
    plain.write_text("north,east\n" + "".join(f"{n},{e}\n" for n, e in square))
    wide = tmp_path / "wide.csv"
    wide.write_text("north,east,radius\n" + "".join(f"{n},{e},20\n" for n, e in square[:3])
                    + f"{square[3][0]},{square[3][1]},\n")  # fmt: skip
    radii = {
        name: sorted({round(1 / abs(s.curvature_1_m), 3)
                      for s in build_course(str(p)).path.segments if s.curvature_1_m})
        for name, p in (("plain", plain), ("wide", wide))
    }  # fmt: skip
    assert radii == {"plain": [6.0], "wide": [6.0, 20.0]}  # the blank one keeps the default


@pytest.mark.parametrize("cell", ["-3", "0", "x", "nan", "5000"])
def test_a_bad_radius_is_a_one_line_error(tmp_path: Path, cell: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(f"north,east,radius\n0,0,10\n40,0,{cell}\n40,40,10\n")
    with pytest.raises(CourseError, match="waypoint 2's radius must be") as info:
        build_course(str(path))
    assert "\n" not in str(info.value)


def test_the_example_field_loop_turns_within_12_deg_s_at_3_m_s_and_is_followed() -> None:
    course = build_course(str(FIELD_LOOP))
    assert 11.0 < course.max_turn_rate_deg_s(3.0) <= 12.0
    sim = PlatformSim(PlatformConfig(speed_m_s=3.0), course)
    truth = Follower(course.path)
    worst = 0.0
    for k in range(round(120.0 / sim.dt_s)):
        sim.step(k * sim.dt_s)
        if k * sim.dt_s > 5.0 and k % 4 == 0:
            truth.update(*sim.car.centre())
            worst = max(worst, abs(truth.cross_track_m))
    assert truth.laps >= 1
    assert worst < 0.15
    tn, te = sim.takeoff_ne_m
    assert min(math.hypot(n - tn, e - te) for n, e in course.path.sample(0.5)) >= 12.0
