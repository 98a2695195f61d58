"""The car on its courses: speed loop, heading loop, path following, waypoint files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from protocol.geodesy import local_point
from sim_vehicle.platform.car import Car, CarParams
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import (
    FIELD_LAT_DEG,
    FIELD_LON_DEG,
    CourseError,
    build_course,
    circle_course,
    figure8_course,
    line_course,
)
from sim_vehicle.platform.path import Follower
from sim_vehicle.platform.path import Path as CoursePath
from sim_vehicle.platform.world import PlatformSim


def _drive(
    sim: PlatformSim, seconds: float, truth: Follower | None = None
) -> list[tuple[float, int, float]]:
    """Step the simulation; (time, segment, true cross-track of the car's centre) per 10 ms."""
    out = []
    for k in range(round(seconds / sim.dt_s)):
        sim.step(k * sim.dt_s)
        if truth is not None and k % 2 == 0:
            truth.update(*sim.car.centre())
            out.append((k * sim.dt_s, truth.segment_index, truth.cross_track_m))
    return out


@pytest.mark.parametrize("path", [line_course(), circle_course(), figure8_course()])
def test_courses_are_closed_loops(path: CoursePath) -> None:
    n, e, h = path.segments[-1].end()
    n0, e0, h0 = path.start()
    assert math.hypot(n - n0, e - e0) < 1e-6
    assert abs((h - h0 + math.pi) % (2 * math.pi) - math.pi) < 1e-9


def test_line_course_holds_the_line_within_centimetres_at_2_m_s() -> None:
    sim = PlatformSim(PlatformConfig(speed_m_s=2.0, gps="rtk"), build_course("line"))
    truth = Follower(sim.course.path)
    track = _drive(sim, 120.0, truth)
    straight = [abs(ct) for t, seg, ct in track if seg in (0, 4) and t > 5.0]
    assert len(straight) > 3000
    assert max(straight) < 0.05
    assert sum(straight) / len(straight) < 0.03
    everywhere = [abs(ct) for t, _, ct in track]
    assert max(everywhere) < 0.10  # the keyhole turns too
    assert truth.laps >= 1  # back and forth, turning round at each end


@pytest.mark.parametrize("speed", [1.5, 2.0])
def test_speed_loop_holds_the_speed_asked_for(speed: float) -> None:
    sim = PlatformSim(PlatformConfig(speed_m_s=speed))
    speeds = []
    for k in range(200 * 40):
        sim.step(k * sim.dt_s)
        if k > 200 * 10:
            speeds.append(sim.car.speed_m_s)
    assert abs(sum(speeds) / len(speeds) - speed) < 0.01
    assert max(abs(v - speed) for v in speeds) < 0.05


@pytest.mark.parametrize("name", ["circle", "figure8"])
def test_circle_and_figure8_are_followed(name: str) -> None:
    sim = PlatformSim(course=build_course(name))
    truth = Follower(sim.course.path)
    track = _drive(sim, 150.0, truth)
    assert max(abs(ct) for t, _, ct in track if t > 5.0) < 0.10
    assert truth.laps >= 1


def test_heading_loop_turns_onto_a_new_heading_without_overshoot() -> None:
    """The heading PID with yaw-rate feedback alone: a 30 degree step, no path law."""
    params = CarParams()
    car = Car(params, 2.5, 0.0, 0.0, 0.0)
    from sim_vehicle.platform.car import Driver

    driver = Driver(car)
    target = math.radians(30.0)
    headings = []
    for k in range(200 * 15):
        if k % 4 == 0:
            driver.control(
                0.02, 2.0, target, 0.0, 0.0, car.heading_rad, car.yaw_rate_rad_s, car.speed_m_s
            )
        car.step(0.005)
        headings.append(car.heading_rad)
    assert abs(headings[-1] - target) < math.radians(0.5)
    assert max(headings) < target + math.radians(3.0)


def test_steering_respects_its_angle_and_rate_limits() -> None:
    params = CarParams(max_steer_deg=25.0, steer_rate_deg_s=40.0)
    car = Car(params, 2.5, 0.0, 0.0, 0.0)
    car.steer_cmd_rad = math.radians(90.0)
    car.step(0.1)
    assert math.degrees(car.steer_rad) == pytest.approx(4.0)
    for _ in range(100):
        car.step(0.1)
    assert math.degrees(car.steer_rad) == pytest.approx(25.0)


def test_plain_gps_makes_the_car_wander_with_its_fix() -> None:
    rtk = PlatformSim(PlatformConfig(gps="rtk", seed=3))
    gps = PlatformSim(PlatformConfig(gps="gps", seed=3))
    errs = []
    for sim in (rtk, gps):
        truth = Follower(sim.course.path)
        track = _drive(sim, 60.0, truth)
        errs.append(max(abs(ct) for t, seg, ct in track if seg in (0, 4) and t > 5.0))
    assert errs[0] < 0.05 < 0.3 < errs[1]


def _write_waypoints(tmp_path: Path) -> dict[str, Path]:
    ne = [(0.0, 0.0), (40.0, 0.0), (40.0, 30.0), (0.0, 30.0)]
    latlon = [local_point(FIELD_LAT_DEG, FIELD_LON_DEG, n, e) for n, e in ne]
    files = {
        "ne.csv": "north,east\n" + "".join(f"{n},{e}\n" for n, e in ne),
        "ll.csv": "# the field\nlat, lon\n" + "".join(f"{a!r},{b!r}\n" for a, b in latlon),
        "ne.json": json.dumps([{"north": n, "east": e} for n, e in ne]),
        "ll.json": json.dumps([{"lat": a, "lon": b} for a, b in latlon]),
    }
    out = {}
    for name, text in files.items():
        (tmp_path / name).write_text(text)
        out[name] = tmp_path / name
    return out


def test_waypoint_files_in_csv_and_json_make_the_same_course(tmp_path: Path) -> None:
    files = _write_waypoints(tmp_path)
    courses = {name: build_course(str(p)) for name, p in files.items()}
    lengths = {name: c.path.length_m for name, c in courses.items()}
    assert len({round(v, 3) for v in lengths.values()}) == 1
    # A rectangle of 140 m perimeter with four 6 m fillets: 140 - 4 * (2 - pi / 2) * 6.
    assert lengths["ne.csv"] == pytest.approx(140.0 - 4 * (2 - math.pi / 2) * 6.0, abs=0.01)
    sim = PlatformSim(course=courses["ll.json"])
    truth = Follower(sim.course.path)
    track = _drive(sim, 90.0, truth)
    assert max(abs(ct) for t, _, ct in track if t > 5.0) < 0.15
    assert truth.laps >= 1
    lat, lon = sim.latlon(0.0, 0.0)
    assert (lat, lon) == pytest.approx((FIELD_LAT_DEG, FIELD_LON_DEG), abs=1e-6)


@pytest.mark.parametrize(
    ("text", "suffix", "why"),
    [
        ("x,y\n1,2\n3,4\n", ".csv", "columns must be lat,lon or north,east"),
        ("north,east\n1,2\n", ".csv", "at least two distinct points"),
        ("north,east\n1,zz\n3,4\n", ".csv", "waypoint 1 is not two numbers"),
        ("lat,lon\n95,0\n1,1\n", ".csv", "not a latitude/longitude"),
        ("[1, 2", ".json", "not valid JSON"),
        ('{"lat": 1}', ".json", "expected a JSON list"),
        ("", ".csv", "empty course file"),
    ],
)
def test_bad_waypoint_files_are_one_line_errors(
    tmp_path: Path, text: str, suffix: str, why: str
) -> None:
    path = tmp_path / f"course{suffix}"
    path.write_text(text)
    with pytest.raises(CourseError, match=why) as info:
        build_course(str(path))
    assert "\n" not in str(info.value)


def test_missing_course_file_is_a_course_error(tmp_path: Path) -> None:
    with pytest.raises(CourseError, match="cannot read course file"):
        build_course(str(tmp_path / "nope.csv"))


def test_default_takeoff_point_keeps_clear_of_the_course() -> None:
    for name in ("line", "circle", "figure8"):
        sim = PlatformSim(course=build_course(name))
        tn, te = sim.takeoff_ne_m
        clearance = min(math.hypot(n - tn, e - te) for n, e in sim.course.path.sample(0.5))
        assert clearance >= 12.0
