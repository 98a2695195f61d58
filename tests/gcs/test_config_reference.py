"""docs/configuration.md is generated (``deckhand config reference``) and must be current."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

import pytest

from bridge.config import OPTION_KEYS, Config, apply_overrides, load_config
from bridge.config_mission import KEYS
from bridge.station.link_spec import LinkSpec
from gcs.cli import build_parser, main
from gcs.config_reference import SECTIONS, options_by_dest, reference

DOC = Path(__file__).resolve().parents[2] / "docs" / "configuration.md"
#: A value for each option of ``OPTION_KEYS`` that is no key's default.
GIVEN: dict[str, Any] = {
    "db": "sqlite:///elsewhere.db", "log_level": "debug", "max_backlog_rows": 7,
    "max_backlog_s": 7.0, "vehicle_sysid": 7, "silence": 7.0, "status_interval": 7.0,
    "fault_action": "land", "beacon_to_vehicle": True,
}  # fmt: skip


def test_the_committed_reference_is_current(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", "reference"]) == 0
    printed = capsys.readouterr().out
    assert printed == DOC.read_text(), (
        "docs/configuration.md is stale: deckhand config reference > docs/configuration.md"
    )


def _row(text: str, key: str) -> str:
    rows = [line for line in text.splitlines() if line.startswith(f"| `{key}` |")]
    assert rows, f"{key} is not in the reference"
    return rows[0]


def test_every_key_is_in_the_reference() -> None:
    text = reference()
    sections = [type(getattr(Config(), name)) for name in SECTIONS]
    names = [f.name for cls in (*sections, LinkSpec) for f in dataclasses.fields(cls)]
    for name in [*names, *KEYS, "log_level"]:
        _row(text, name)
    assert "`--hook-length M`" in _row(text, "hook_length_m")
    assert "| m |" in _row(text, "hook_length_m")
    assert "`--missing-action hold\\|return\\|land`" in _row(text, "missing_action")
    assert "`--set transit_height_m=VALUE`" in _row(text, "transit_height_m")
    assert "| `0.05` | s |" in _row(text, "fix_latency_s")  # the rig's, not LinkTiming's 0
    assert "| not set |" in _row(text, "vehicle_sysid")
    assert "`--silence S`" in _row(text, "silence_s")


@pytest.mark.parametrize(("section", "key", "dest"), OPTION_KEYS)
def test_each_listed_option_sets_its_key(section: str, key: str, dest: str) -> None:
    """What the reference says of an option is what ``apply_overrides`` does with it."""
    assert dest in options_by_dest(), f"no command has the option of {dest}"
    config = apply_overrides(Config(), argparse.Namespace(**{dest: GIVEN[dest]}))
    table = getattr(config, section) if section else config
    assert getattr(table, key) == GIVEN[dest]


def test_the_bridge_takes_its_status_interval_from_the_file(tmp_path: Path) -> None:
    from gcs.commands.bridge import runtime_config

    toml = tmp_path / "d.toml"
    toml.write_text("[station]\nstatus_interval_s = 2.5\n")
    links = ["--platform", "udp::14600", "--vehicle", "udp::14550", "--config", str(toml)]
    for extra, expected in (([], 2.5), (["--status-interval", "9"], 9.0)):
        args = build_parser().parse_args(["bridge", *links, *extra])
        config = apply_overrides(load_config(toml), args)
        assert runtime_config(args, config).recording.status_interval_s == expected
