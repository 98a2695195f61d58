"""Endpoint URLs: the router's options taken off, the link's kept, bad ones one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from bridge.config import ConfigError, config_from_dict, load_config, to_toml
from bridge.router.endpoint import EndpointError, OutConfig, endpoints_of, parse_endpoint


def test_options_come_off_the_link_url() -> None:
    spec = parse_endpoint(
        "udpout:127.0.0.1:14550?types=heartbeat,GLOBAL_POSITION_INT&readonly=1&name=qgc", "out1"
    )
    assert spec.name == "qgc"
    assert spec.url == "udpout:127.0.0.1:14550"
    assert spec.types == frozenset({"HEARTBEAT", "GLOBAL_POSITION_INT"})
    assert spec.readonly and not spec.control


def test_a_listeners_own_options_stay_on_its_url() -> None:
    spec = parse_endpoint("udp:127.0.0.1:14560?peer=127.0.0.1&control=1", "out2")
    assert (spec.name, spec.url, spec.control) == (
        "out2",
        "udp:127.0.0.1:14560?peer=127.0.0.1",
        True,
    )


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("udpout:127.0.0.1:14550?types=HEARTBEAT,NO_SUCH", "unknown message 'NO_SUCH'"),
        ("udpout:127.0.0.1:14550?readonly=maybe", "is not 1 or 0"),
        ("udpout:127.0.0.1:14550?readonly=1&control=1", "exclude each other"),
        ("udpout:127.0.0.1:14550?peer=127.0.0.1", "takes no options"),
        ("udpout:127.0.0.1", "needs HOST:PORT"),
        ("udpout:127.0.0.1:1?types=HEARTBEAT&types=ATTITUDE", "given twice"),
    ],
)
def test_bad_endpoints_are_one_line(text: str, why: str) -> None:
    with pytest.raises(EndpointError, match=why) as info:
        parse_endpoint(text, "out1")
    assert "\n" not in str(info.value)


def test_names_default_in_order_and_must_differ() -> None:
    specs = endpoints_of((OutConfig("udpout:127.0.0.1:1"), OutConfig("tcpin:127.0.0.1:0")))
    assert [s.name for s in specs] == ["out1", "out2"]
    with pytest.raises(EndpointError, match="used twice"):
        endpoints_of((OutConfig("udpout:127.0.0.1:1", "a"), OutConfig("udpout:127.0.0.1:2", "a")))


def test_out_tables_in_the_configuration_file_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    config = config_from_dict(
        {"out": [{"url": "udpout:127.0.0.1:14550?readonly=1", "name": "qgc"}]}
    )
    assert config.endpoints()[0].readonly
    path = tmp_path / "deckhand.toml"
    path.write_text(to_toml(config))
    assert load_config(path) == config
    with pytest.raises(ConfigError, match="out: endpoint"):
        config_from_dict({"out": [{"url": "udpout:127.0.0.1:14550?control=2"}]})


def _bridge_runtime_config(*extra: str):  # type: ignore[no-untyped-def]
    import argparse

    from bridge.config import config_from_args
    from gcs.commands import bridge as bridge_command

    p = argparse.ArgumentParser()
    bridge_command.add_arguments(p)
    args = p.parse_args(["--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0", *extra])
    return bridge_command.runtime_config(args, config_from_args(args))


def test_the_bridges_out_options_reach_the_runtime() -> None:
    from gcs.runtime.core import RuntimeConfigError

    rc = _bridge_runtime_config(
        "--out", "udpout:127.0.0.1:14550?control=1", "--out", "tcpin:127.0.0.1:0?name=mp"
    )
    assert [(e.name, e.control) for e in rc.endpoints] == [("out1", True), ("mp", False)]
    assert rc.platform_sysid == 17
    with pytest.raises(RuntimeConfigError, match="MAVSDK holds the vehicle link"):
        _bridge_runtime_config(
            "--out", "udpout:127.0.0.1:14550", "--backend", "mavsdk", "--flavor", "px4"
        )
    with pytest.raises(RuntimeConfigError, match="platform-sysid"):
        _bridge_runtime_config("--out", "udpout:127.0.0.1:14550", "--platform-sysid", "300")
    off = _bridge_runtime_config("--out", "udpout:127.0.0.1:14550", "--platform-sysid", "0")
    assert off.platform_sysid is None


def test_the_beacon_to_the_vehicle_by_option_and_by_file(tmp_path: Path) -> None:
    from gcs.runtime.core import RuntimeConfigError

    assert not _bridge_runtime_config().beacon_to_vehicle  # off unless asked
    assert _bridge_runtime_config("--beacon-to-vehicle").beacon_to_vehicle  # no --out needed
    path = tmp_path / "deckhand.toml"
    path.write_text("[router]\nbeacon_to_vehicle = true\n")
    config = load_config(path)
    assert config.router.beacon_to_vehicle
    assert load_config(_written(tmp_path, to_toml(config))) == config
    assert _bridge_runtime_config("--config", str(path)).beacon_to_vehicle
    with pytest.raises(ConfigError, match=r"router\.beacon_to_vehicle"):
        config_from_dict({"router": {"beacon_to_vehicle": 1}})
    with pytest.raises(RuntimeConfigError, match="beacon-to-vehicle needs the pymavlink"):
        _bridge_runtime_config("--beacon-to-vehicle", "--backend", "mavsdk", "--flavor", "px4")


def _written(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "again.toml"
    path.write_text(text)
    return path
