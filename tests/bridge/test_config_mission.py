"""The ``[mission]`` table: every guidance and mission parameter from TOML and the command
line, with defaults that are the simulators' own (one source: bridge/rig.py)."""

from __future__ import annotations

import argparse
import dataclasses
import typing
from pathlib import Path
from typing import Any

import pytest

from bridge.config import ConfigError, config_from_args, load_config, to_toml
from bridge.config_mission import KEYS, MissionSettings
from bridge.mission.config import MissionConfig
from gcs.runtime.options import add_mission_arguments, runtime_config
from sim_vehicle.heli.params import Params
from sim_vehicle.platform.config import PlatformConfig


def _args(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_mission_arguments(p)
    return p.parse_args(["--platform", "udp:127.0.0.1:14600", "--vehicle", "udp:127.0.0.1:14550",
                         *argv])  # fmt: skip


def _mission(*argv: str) -> MissionConfig:
    args = _args(*argv)
    settings = runtime_config(args, config_from_args(args), source="bridge").pilot
    assert settings is not None
    return settings.mission


def _value(cfg: MissionConfig, key: str) -> Any:
    for obj in (cfg, cfg.guidance, cfg.guidance.timing, cfg.guidance.gate):
        if key in {f.name for f in dataclasses.fields(obj)}:
            return getattr(obj, key)
    raise KeyError(key)


def test_the_bridges_defaults_are_the_simulators() -> None:
    cfg = _mission()
    platform = PlatformConfig()
    geo = platform.geometry
    assert cfg.guidance.hook_length_m == Params("ardupilot")["SIM_HOOK_M"] == 1.0
    assert cfg.antenna_above_deck_m == pytest.approx(geo.antenna_height_m - geo.deck_height_m)
    assert cfg.guidance.timing.fix_latency_s == platform.gps_latency_s == 0.05
    assert cfg.guidance.timing.platform_baud is None  # the platform link's own


def test_file_values_reach_the_mission_and_options_win(tmp_path: Path) -> None:
    path = tmp_path / "deckhand.toml"
    path.write_text(
        "[mission]\nhook_length_m = 2.5\nantenna_above_deck_m = 0.8\nfix_latency_s = 0.08\n"
        "descend_speed_m_s = 0.7\nalign_dwell_s = 2\nsettle_s = 4.0\nplatform_baud = 19200\n"
        'missing_action = "land"\ntransit_height_m = 5.0\n'
    )
    cfg = _mission("--config", str(path))
    assert (cfg.guidance.hook_length_m, cfg.antenna_above_deck_m) == (2.5, 0.8)
    assert (cfg.guidance.timing.fix_latency_s, cfg.guidance.timing.platform_baud) == (0.08, 19200)
    assert (cfg.descend_speed_m_s, cfg.align_dwell_s, cfg.guidance.gate.settle_s) == (0.7, 2.0, 4.0)
    assert (cfg.missing_action, cfg.transit_height_m) == ("land", 5.0)
    over = _mission("--config", str(path), "--hook-length", "1.2", "--fix-latency", "0.02",
                    "--descend-speed", "0.4", "--align-dwell", "0.5", "--antenna-above-deck",
                    "0.55", "--missing-action", "hold", "--set", "transit_height_m=6",
                    "--set", "settle_s=2.5")  # fmt: skip
    assert (over.guidance.hook_length_m, over.guidance.timing.fix_latency_s) == (1.2, 0.02)
    assert (over.descend_speed_m_s, over.align_dwell_s, over.antenna_above_deck_m) == (
        0.4, 0.5, 0.55)  # fmt: skip
    assert (over.missing_action, over.transit_height_m, over.guidance.gate.settle_s) == (
        "hold", 6.0, 2.5)  # fmt: skip
    assert over.guidance.timing.platform_baud == 19200  # the file's, not given again


def _changed(tp: Any, default: Any) -> Any:
    if tp is bool:
        return not default
    if typing.get_origin(tp) is typing.Literal:
        return next(a for a in typing.get_args(tp) if a != default)
    if default is None or typing.get_origin(tp) is tuple:
        return None
    return default + 1 if isinstance(default, int) else default * 1.25


@pytest.mark.parametrize("key", sorted(KEYS))
def test_every_key_is_set_on_the_command_line(key: str) -> None:
    default = _value(MissionSettings().mission_config("ardupilot", "setpoints", 3.0), key)
    new = _changed(KEYS[key][1], default)
    if new is None:
        pytest.skip(f"{key}: no default to change ({default!r})")
    text = str(new).lower() if isinstance(new, bool) else repr(new).strip("'")
    cfg = _mission("--set", f"{key}={text}")
    assert _value(cfg, key) == (pytest.approx(new) if isinstance(new, float) else new)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("[mission]\nhook_lenght_m = 1.0\n", "unknown key mission.hook_lenght_m"),
        ('[mission]\nhook_length_m = "long"\n', "mission.hook_length_m: expected a number"),
        ("[mission]\ndescend_speed_m_s = -0.5\n", "mission: descend_speed_m_s must be positive"),
        ('[mission]\nmissing_action = "panic"\n', "mission.missing_action: expected one of"),
        ("mission = 3\n", "mission: expected a table"),
    ],
)
def test_bad_values_are_one_line_naming_the_key(tmp_path: Path, text: str, words: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=words) as info:
        load_config(path)
    assert "\n" not in str(info.value)


def test_a_bad_set_is_one_line() -> None:
    with pytest.raises(ConfigError, match="not a \\[mission\\] key"):
        config_from_args(_args("--set", "nope=1"))
    with pytest.raises(ConfigError, match="--set hook_length_m: expected a number"):
        config_from_args(_args("--set", "hook_length_m=long"))


def test_the_mission_table_round_trips(tmp_path: Path) -> None:
    config = config_from_args(_args("--hook-length", "1.5", "--set", "buckets=[2, 3]"))
    text = to_toml(config)
    assert "hook_length_m = 1.5" in text and "buckets = [2, 3]" in text
    assert "fix_latency_s = 0.05" in text  # defaults are shown too
    path = tmp_path / "again.toml"
    path.write_text(text)
    assert load_config(path) == config
