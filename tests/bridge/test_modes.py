"""One mode table: every name to its number and back, for both flavours, and the mission's
modes (and the simulator's) read from it."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission.commands import SetMode
from bridge.modes import (
    ARDUCOPTER_MODES,
    AUTOPILOTS,
    MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_PX4,
    MISSION_MODE_NUMBERS,
    MISSION_MODES,
    PX4_TABLE,
    flavor_mode_name,
    mode_name,
    mode_number,
    px4_custom_mode,
    px4_split,
)
from bridge.pilot.mavlink_side import CommandEncoder
from sim_vehicle.heli.modes import ModeTable

CUSTOM = 1  # MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


def test_every_arducopter_name_round_trips() -> None:
    for number, name in ARDUCOPTER_MODES.items():
        assert mode_number(MAV_AUTOPILOT_ARDUPILOTMEGA, name) == number
        assert mode_name(MAV_AUTOPILOT_ARDUPILOTMEGA, CUSTOM, number) == name
        assert flavor_mode_name("ardupilot", number) == name


def test_every_px4_name_round_trips_in_both_spellings() -> None:
    for (main, sub), mavutil_name, px4_name in PX4_TABLE:
        word = px4_custom_mode(main, sub)
        for name in (mavutil_name, px4_name):
            assert mode_number(MAV_AUTOPILOT_PX4, name) == word
        assert mode_name(MAV_AUTOPILOT_PX4, CUSTOM, word) == mavutil_name
        assert flavor_mode_name("px4", word) == px4_name
        assert px4_split(word) == (main, sub)
    assert flavor_mode_name("px4", px4_custom_mode(4, 77)) == "Mode(4.77)"
    assert flavor_mode_name("ardupilot", 99) == "Mode(99)"


def test_the_mission_s_modes() -> None:
    assert MISSION_MODE_NUMBERS["ardupilot"] == {
        "guided": 4, "follow": 23, "hold": 17, "return": 6, "land": 9,
    }  # fmt: skip
    px4 = {mode: px4_split(n) for mode, n in MISSION_MODE_NUMBERS["px4"].items()}
    assert px4 == {"guided": (6, 0), "follow": (4, 8), "hold": (4, 3), "return": (4, 5),
                   "land": (4, 6)}  # fmt: skip
    for flavor, names in MISSION_MODES.items():
        for mode, name in names.items():
            number = MISSION_MODE_NUMBERS[flavor][mode]
            assert flavor_mode_name(flavor, number) == name  # what the mission hears back
            assert mode_number(AUTOPILOTS[flavor], name) == number


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_set_mode_asks_for_the_table_s_number(flavor: str) -> None:
    enc = CommandEncoder(mavlink.MAVLink(None, 255, 190), flavor)
    for mode, number in MISSION_MODE_NUMBERS[flavor].items():
        (msg,) = enc.encode(SetMode(mode), 0.0)  # type: ignore[arg-type]
        asked = (int(msg.param2), int(msg.param3))
        assert asked == ((number, 0) if flavor == "ardupilot" else px4_split(number))


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_the_simulator_flies_the_same_table(flavor: str) -> None:
    table = ModeTable(flavor)
    for name in MISSION_MODES[flavor].values():
        number = table.number(name)
        assert number == mode_number(AUTOPILOTS[flavor], name)
        found = table.lookup(number)
        assert found is not None and found[0] == flavor_mode_name(flavor, number) == name
