"""The bridge's backend, mode and key options checked together, and MAVSDK's URLs."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from bridge.config_values import ConfigError
from bridge.pilot.options import ChoiceError, add_pilot_arguments, mavsdk_url, pilot_choice
from gcs.runtime.options import add_mission_arguments, flavor_of, mission_config


def parse(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_mission_arguments(p)
    return p.parse_args(list(argv))


def test_defaults_are_pymavlink_setpoints_unsigned() -> None:
    args = parse()
    choice = pilot_choice(args, flavor_of(args))
    assert (choice.backend, choice.follow, choice.signing_key) == ("pymavlink", False, None)
    assert mission_config(args, "ardupilot", None).control == "setpoints"


def test_follow_mode_takes_the_flavor_given(tmp_path: Path) -> None:
    key = tmp_path / "k"
    key.write_text("a-passphrase\n")
    args = parse("--mode", "follow", "--flavor", "px4", "--signing-key", str(key),
                 "--follow-beacon")  # fmt: skip
    assert flavor_of(args) == "px4"
    choice = pilot_choice(args, "px4")
    assert choice.follow and choice.follow_beacon and choice.signing_key is not None
    assert len(choice.signing_key) == 32
    cfg = mission_config(args, "px4", None)
    assert cfg.control == "follow" and cfg.flavor == "px4"


@pytest.mark.parametrize(
    ("argv", "flavor", "words"),
    [
        (("--backend", "mavsdk", "--mode", "offboard", "--signing-key", "k"), "px4",
         "no MAVLink signing"),
        (("--backend", "mavsdk", "--mode", "follow"), "px4", "pymavlink"),
        (("--backend", "mavsdk",), "ardupilot", "for PX4"),
        (("--signing-key", "/nonexistent/heli.key"), "ardupilot", "cannot read signing key"),
    ],
)  # fmt: skip
def test_what_cannot_work_is_one_line(argv: tuple[str, ...], flavor: str, words: str) -> None:
    p = argparse.ArgumentParser()
    add_pilot_arguments(p)
    p.add_argument("--mode")
    with pytest.raises(ChoiceError, match=words) as info:
        pilot_choice(p.parse_args(list(argv)), flavor)
    assert "\n" not in str(info.value)


def test_mavsdk_urls() -> None:
    assert mavsdk_url("udp:0.0.0.0:14540") == "udpin://0.0.0.0:14540"
    assert mavsdk_url("udpout:10.0.0.2:14550") == "udpout://10.0.0.2:14550"
    assert mavsdk_url("tcp:127.0.0.1:5760") == "tcpout://127.0.0.1:5760"
    assert mavsdk_url("/dev/ttyUSB0", 921600) == "serial:///dev/ttyUSB0:921600"
    with pytest.raises(ChoiceError, match="bad link URL"):
        mavsdk_url("carrier-pigeon:1")


def test_mavsdk_cannot_pin_a_peer() -> None:
    """MAVSDK opens the link itself: a pin it would not keep is refused, not dropped."""
    with pytest.raises(ChoiceError, match="cannot pin") as info:
        mavsdk_url("udp:0.0.0.0:14540?peer=10.0.0.2:14550")
    assert "\n" not in str(info.value)


def test_the_stall_time_reaches_the_mission_and_must_be_positive() -> None:
    assert mission_config(parse(), "ardupilot", None).stall_s == 60.0
    assert mission_config(parse("--stall-time", "90"), "ardupilot", None).stall_s == 90.0
    with pytest.raises(ConfigError, match="stall_s must be positive"):
        mission_config(parse("--stall-time", "0"), "ardupilot", None)
