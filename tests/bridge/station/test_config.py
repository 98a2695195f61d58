"""Configuration: TOML file, options over it, one-line errors naming the key, config show."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from bridge.config import (
    Config,
    ConfigError,
    add_config_arguments,
    config_from_args,
    config_from_dict,
    load_config,
    to_toml,
)
from gcs.cli import main

GOOD = """
log_level = "debug"

[database]
url = "sqlite:////var/lib/deckhand/field.db"

[recorder]
commit_interval_s = 0.5

[station]
heartbeat_timeout_s = 2

[[links]]
name = "platform"
role = "platform"
url = "udp:0.0.0.0:14600"

[[links]]
name = "heli"
role = "vehicle"
url = "/dev/ttyUSB0"
baud = 115200
"""


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_config_arguments(p)
    return p.parse_args(argv)


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "deckhand.toml"
    path.write_text(text)
    return path


def test_file_values_are_typed(tmp_path: Path) -> None:
    config = load_config(write(tmp_path, GOOD))
    assert config.log_level == "debug"
    assert config.database.url == "sqlite:////var/lib/deckhand/field.db"
    assert config.recorder.commit_interval_s == 0.5
    assert config.station.heartbeat_timeout_s == 2.0
    assert isinstance(config.station.heartbeat_timeout_s, float)
    assert [(lk.name, lk.role, lk.baud) for lk in config.links] == [
        ("platform", "platform", None),
        ("heli", "vehicle", 115200),
    ]
    specs = config.link_specs()
    assert specs[1].url == "/dev/ttyUSB0" and specs[1].role == "vehicle"


def test_defaults_without_a_file() -> None:
    assert load_config(None) == Config()
    assert config_from_args(parse([])) == Config()


def test_options_override_the_file(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD)
    args = parse(
        [
            "--config", str(path),
            "--platform", "udp::15000", "--platform", "/dev/ttyS1",
            "--baud", "38400", "--db", "sqlite:///other.db", "--log-level", "warning",
        ]
    )  # fmt: skip
    config = config_from_args(args)
    assert config.database.url == "sqlite:///other.db"
    assert config.log_level == "warning"
    assert [(lk.name, lk.role, lk.url, lk.baud) for lk in config.links] == [
        ("heli", "vehicle", "/dev/ttyUSB0", 115200),  # kept: no --vehicle given
        ("platform", "platform", "udp::15000", None),
        ("platform2", "platform", "/dev/ttyS1", 38400),
    ]
    assert config.recorder.commit_interval_s == 0.5  # untouched file value


def test_round_trip_through_toml(tmp_path: Path) -> None:
    config = config_from_args(
        parse(["--config", str(write(tmp_path, GOOD)), "--vehicle", "tcp:h:5760"])
    )
    again = load_config(write(tmp_path, to_toml(config)))
    assert again == config


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("colour = 1", "unknown key colour"),
        ("[recorder]\ncommit_every = 1", "unknown key recorder.commit_every"),
        ('[recorder]\ncommit_interval_s = "fast"', "recorder.commit_interval_s: expected a number"),
        ("[recorder]\ncommit_interval_s = -1", "recorder.commit_interval_s: must be positive"),
        ("[recorder]\nrecord_raw = 1", "recorder.record_raw: expected true or false"),
        ("[station]\nstats_window_s = true", "station.stats_window_s: expected a number"),
        ("[database]\nurl = 5", "database.url: expected a string"),
        ('[[links]]\nname = "a"\nrole = "boat"\nurl = "udp::1"', "links[0].role"),
        ('[[links]]\nname = "a"\nrole = "raw"\nurl = "nope"', "links[0].url: bad link URL"),
        ('[[links]]\nname = "a"\nrole = "raw"\nurl = "udp::1"\nspeed = 3', "links[0].speed"),
        ('[[links]]\nname = "a"\nrole = "raw"', "missing key links[0].url"),
        ('[[links]]\nname = "a"\nrole = "raw"\nurl = "udp::1"\nbaud = "x"', "links[0].baud"),
        ('[[links]]\nname="a"\nrole="raw"\nurl="udp::1"\n[[links]]\nname="a"\nrole="raw"\nurl="udp::2"',
         "duplicate link name"),
        ('log_level = "loud"', "log_level"),
        ("database = 3", "database: expected a table"),
        ("this is = not toml", "config"),
    ],
)  # fmt: skip
def test_bad_files_are_one_line_errors_naming_the_key(
    tmp_path: Path, text: str, needle: str
) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, text))
    message = str(info.value)
    assert needle in message and "\n" not in message


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read config"):
        load_config(tmp_path / "none.toml")


def test_config_from_dict_checks_too() -> None:
    with pytest.raises(ConfigError, match="unknown key x"):
        config_from_dict({"x": 1})


def test_make_station_uses_the_links() -> None:
    station = config_from_dict(
        {"links": [{"name": "p", "role": "platform", "url": "udp:127.0.0.1:0"}]}
    ).make_station()
    assert list(station.links) == ["p"] and station.role("p") == "platform"


def test_config_show_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, GOOD)
    assert main(["config", "show", "--config", str(path), "--db", "sqlite:///o.db"]) == 0
    out = capsys.readouterr().out
    assert 'url = "sqlite:///o.db"' in out and 'name = "heli"' in out
    assert main(["config", "show", "--config", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot read config" in err


def test_config_show_stays_headless(tmp_path: Path) -> None:
    code = (
        "import sys, argparse; import bridge.config, bridge.station.station; "
        "import gcs.commands.config as c; "
        "p = argparse.ArgumentParser(); c.add_arguments(p); c.run(p.parse_args(['show'])); "
        "assert 'textual' not in sys.modules and 'sqlalchemy' not in sys.modules, 'heavy import'"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "[database]" in result.stdout


def test_vehicle_sysid_from_the_file_and_the_option(tmp_path: Path) -> None:
    """``[station] vehicle_sysid`` pins the vehicle's system; ``--vehicle-sysid`` wins."""
    from bridge.pilot.options import add_pilot_arguments

    path = write(tmp_path, GOOD.replace("[station]\n", "[station]\nvehicle_sysid = 3\n"))
    config = load_config(path)
    assert config.station.vehicle_sysid == 3
    assert load_config(write(tmp_path, to_toml(config))) == config
    p = argparse.ArgumentParser()
    add_config_arguments(p)
    add_pilot_arguments(p)
    given = config_from_args(p.parse_args(["--config", str(path), "--vehicle-sysid", "7"]))
    assert given.station.vehicle_sysid == 7
    vehicle_link = [{"name": "v", "role": "vehicle", "url": "udp:127.0.0.1:0"}]
    station = config_from_dict({"links": vehicle_link, "station": {"vehicle_sysid": 9}})
    assert station.make_station().vehicle("v").system_id == 9
    for bad in (0, 256):
        with pytest.raises(ConfigError, match=r"station\.vehicle_sysid") as info:
            load_config(write(tmp_path, f"[station]\nvehicle_sysid = {bad}\n"))
        assert "\n" not in str(info.value)


@pytest.mark.parametrize("value", ["0", "256", "one"])
def test_bad_vehicle_sysid_is_a_one_line_usage_error(
    value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["bridge", "--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0",
            "--vehicle-sysid", value]  # fmt: skip
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "--vehicle-sysid" in lines[0] and "1-255" in lines[0], lines


def test_bad_vehicle_sysid_in_the_file_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, "[station]\nvehicle_sysid = 300\n")
    argv = ["console", "--config", str(path), "--platform", "udp:127.0.0.1:0",
            "--vehicle", "udp:127.0.0.1:0"]  # fmt: skip
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "station.vehicle_sysid" in lines[0], lines


def test_fault_action_from_the_file_and_the_option(tmp_path: Path) -> None:
    from bridge.pilot.options import add_pilot_arguments

    p = argparse.ArgumentParser()
    add_config_arguments(p)
    add_pilot_arguments(p)
    path = str(write(tmp_path, '[pilot]\nfault_action = "land"\n'))
    assert config_from_args(p.parse_args([])).pilot.fault_action == "hold"
    assert config_from_args(p.parse_args(["--config", path])).pilot.fault_action == "land"
    over = p.parse_args(["--config", path, "--fault-action", "return"])
    assert config_from_args(over).pilot.fault_action == "return"
    assert 'fault_action = "land"' in to_toml(load_config(path))
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, '[pilot]\nfault_action = "fly"\n'))
    assert str(info.value).endswith(
        "pilot.fault_action: expected one of hold, return, land, got 'fly'"
    )


@pytest.mark.parametrize("command", ["bridge", "console"])
def test_a_bad_fault_action_is_a_one_line_usage_error(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as info:
        main([command, "--platform", "udp::1", "--vehicle", "udp::2", "--fault-action", "fly"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--fault-action" in err and "'fly'" in err


def test_the_log_commands_silence_option_is_the_stations_one_knob(tmp_path: Path) -> None:
    from gcs.commands import log

    p = argparse.ArgumentParser()
    log.add_arguments(p)
    path = tmp_path / "deckhand.toml"
    path.write_text("[station]\nsilence_s = 4.0\n")
    from_file = config_from_args(p.parse_args(["--config", str(path)]))
    assert from_file.station.silence_s == 4.0
    config = config_from_args(p.parse_args(["--config", str(path), "--silence", "0.5"]))
    assert config.station.silence_s == 0.5
