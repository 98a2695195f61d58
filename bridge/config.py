"""The station's configuration: a TOML file (``--config FILE``) overridden by options.

Typed frozen dataclasses, loaded with ``tomllib``. Every key is checked: an unknown key or a
value of the wrong type is a ``ConfigError`` whose one-line message names the key. The file::

    log_level = "info"

    [database]
    url = "sqlite:///deckhand.db"

    [recorder]
    commit_interval_s = 0.25
    max_backlog_rows = 200000  # rows waiting for the database, at most; then it sheds
    max_backlog_s = 60.0       # seconds of rows waiting, at most (oldest raw chunks go first)

    [station]
    stats_window_s = 5.0
    heartbeat_timeout_s = 3.0  # vehicle lost after this, for the station and the mission
    silence_s = 2.0            # a link without bytes this long is silent (deckhand log --silence)
    vehicle_sysid = 1          # optional: fly only this MAVLink system (else the first heard)

    [pilot]                    # deckhand bridge and console
    fault_action = "hold"      # after an internal fault or a signal: hold | return | land

    [router]                   # the endpoints' router and the platform's beacon
    beacon_to_vehicle = false  # the platform's beacon to the vehicle too (ArduPilot FOLLOW)

    [mission]                  # every guidance and mission parameter: bridge.config_mission
    antenna_above_deck_m = 0.6 # measured on the platform (docs/guidance.md)
    hook_length_m = 1.0
    fix_latency_s = 0.05

    [[links]]
    name = "platform"
    role = "platform"          # platform | vehicle | raw
    url = "udp:0.0.0.0:14600"

    [[links]]
    name = "heli"
    role = "vehicle"
    url = "/dev/ttyUSB0"
    baud = 57600

    [[out]]                    # another ground station on the vehicle's traffic (bridge.router)
    name = "qgc"
    url = "udpout:127.0.0.1:14550?readonly=1"

Command-line options (``add_config_arguments``) win over the file: ``--platform URL`` (again
for more links) replaces the file's platform links, ``--vehicle URL`` its vehicle links,
``--out URL`` (``bridge.router.endpoint.add_out_arguments``; again for more) its ``[[out]]``
tables, ``--baud`` sets the rate of bare serial devices given on the command line, ``--db URL`` the
database, ``--log-level`` the log level; ``--max-backlog-rows`` and ``--max-backlog-s``
(``add_recorder_arguments``, for the commands that record) the recorder's limits;
``--vehicle-sysid N`` (the bridge's and the console's, ``bridge.pilot.options``) the station's
``vehicle_sysid``; ``--silence S`` (``deckhand log``'s) the station's ``silence_s``, the one
silence detector's; ``--fault-action`` (the bridge's and the console's option) the pilot's
``fault_action``; ``--beacon-to-vehicle`` the router's ``beacon_to_vehicle``; the
``[mission]`` options (``bridge.config_mission.add_mission_options``:
``--hook-length``, ``--antenna-above-deck``, ``--fix-latency``, ``--set KEY=VALUE``...) its
keys. ``to_toml(config)`` writes the effective configuration back (``deckhand
config show``). This module imports neither Textual nor SQLAlchemy.
"""

from __future__ import annotations

import argparse
import dataclasses
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

from bridge.config_mission import MissionSettings, cli_mission, mission_settings, mission_toml
from bridge.config_values import ConfigError, build_table, toml_value
from bridge.links.url import LinkUrlError, parse_link_url
from bridge.router.endpoint import EndpointError, EndpointSpec, OutConfig, endpoints_of
from bridge.station.link_spec import ROLES, LinkSpec, Role
from bridge.station.vehicle_state import HEARTBEAT_TIMEOUT_S

if typing.TYPE_CHECKING:
    from bridge.links.base import Backoff
    from bridge.station.station import Station

LOG_LEVELS: Final = ("debug", "info", "warning", "error")
SYSID_MAX: Final = 255
FaultAction = typing.Literal["hold", "return", "land"]
#: The options that set one key each, as ``apply_overrides`` applies them and the reference
#: (``deckhand config reference``, docs/configuration.md) lists them: (section, key, the
#: option's argparse dest; "" is the top level). The links (``--platform``, ``--vehicle``,
#: ``--baud``) and ``[mission]`` (``bridge.config_mission``) have their own.
OPTION_KEYS: Final = (
    ("database", "url", "db"),
    ("", "log_level", "log_level"),
    ("recorder", "max_backlog_rows", "max_backlog_rows"),
    ("recorder", "max_backlog_s", "max_backlog_s"),
    ("station", "vehicle_sysid", "vehicle_sysid"),
    ("station", "silence_s", "silence"),
    ("station", "status_interval_s", "status_interval"),
    ("pilot", "fault_action", "fault_action"),
    ("router", "beacon_to_vehicle", "beacon_to_vehicle"),
)


#: The environment variable naming every command's database when neither ``--db`` nor the
#: file names one (a URL or a path; ``gcs.storage.db.resolve_url``).
ENV_DB: Final = "DECKHAND_DB"


@dataclass(frozen=True, slots=True)
class DatabaseConfig:
    """Where every session is recorded: an SQLAlchemy URL or an SQLite file path."""

    #: The default: ``$DECKHAND_DB`` (a URL or a path) when set, else ./deckhand.db.
    url: str = "sqlite:///deckhand.db"


@dataclass(frozen=True, slots=True)
class RecorderConfig:
    """How the recorder batches: a commit at least every ``commit_interval_s``.

    While the database cannot take rows, at most ``max_backlog_rows`` rows and
    ``max_backlog_s`` seconds of them wait; past that the oldest raw chunks are shed first.
    """

    commit_interval_s: float = 0.25  # events are converted and committed at least this often
    record_raw: bool = True  # keep every chunk's raw bytes (what replay and export need)
    queue_size: int = 100_000  # the station's events waiting for the recorder (then dropped)
    max_backlog_rows: int = 200_000
    max_backlog_s: float = 60.0


@dataclass(frozen=True, slots=True)
class StationConfig:
    """The links' runtime: rates, timeouts, reconnection, the one vehicle to fly."""

    stats_window_s: float = 5.0  # the window of the links' rates and loss
    #: The vehicle is lost after this long without its HEARTBEAT (the mission's too).
    heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S
    reconnect_initial_s: float = 0.25  # a link that fails is reopened after this, then longer
    reconnect_max_s: float = 5.0  # up to this between attempts
    serial_watch_s: float = 1.0  # how often a serial link's device path is checked (unplugged?)
    silence_s: float = 2.0  # a link without bytes this long is silent (link.silent event)
    status_interval_s: float = 5.0  # between the status lines of deckhand log and bridge
    #: The vehicle's MAVLink system id (1-255) to pin; None: the first autopilot heard.
    vehicle_sysid: int | None = None

    def backoff(self) -> Backoff:
        from bridge.links.base import Backoff

        return Backoff(self.reconnect_initial_s, self.reconnect_max_s)


@dataclass(frozen=True, slots=True)
class PilotSettings:
    """The pilot's: ``fault_action`` is the safe state after an internal fault."""

    fault_action: FaultAction = "hold"


@dataclass(frozen=True, slots=True)
class RouterSettings:
    """The router's (``bridge/router/``): where the platform's MAVLink beacon goes besides the
    ``[[out]]`` endpoints."""

    #: Send the platform's beacon (HEARTBEAT and GLOBAL_POSITION_INT under its own system id,
    #: ``--platform-sysid``) to the vehicle link as well: what ArduPilot FOLLOW follows with
    #: FOLL_SYSID set to that id. Needs a platform link; works without endpoints.
    beacon_to_vehicle: bool = False


@dataclass(frozen=True, slots=True)
class Config:
    links: tuple[LinkSpec, ...] = ()  # the [[links]] tables, as the station opens them
    database: DatabaseConfig = field(default_factory=DatabaseConfig)
    recorder: RecorderConfig = field(default_factory=RecorderConfig)
    station: StationConfig = field(default_factory=StationConfig)
    pilot: PilotSettings = field(default_factory=PilotSettings)
    router: RouterSettings = field(default_factory=RouterSettings)
    #: Every guidance and mission parameter given (``bridge.config_mission``).
    mission: MissionSettings = field(default_factory=MissionSettings)
    log_level: str = "info"
    #: The [[out]] tables: other ground stations on the vehicle's traffic (the router).
    out: tuple[OutConfig, ...] = ()

    def link_specs(self) -> tuple[LinkSpec, ...]:
        return self.links

    def endpoints(self) -> tuple[EndpointSpec, ...]:
        """The router's endpoints (checked when the configuration was)."""
        return endpoints_of(self.out)

    def make_station(self) -> Station:
        """A Station with these links and settings (not started)."""
        from bridge.station.station import Station

        s = self.station
        return Station(
            self.link_specs(),
            backoff=s.backoff(),
            stats_window_s=s.stats_window_s,
            heartbeat_timeout_s=s.heartbeat_timeout_s,
            serial_watch_s=s.serial_watch_s,
            silence_s=s.silence_s,
            vehicle_system=s.vehicle_sysid,
        )


def _check(config: Config) -> Config:
    seen: set[str] = set()
    for i, link in enumerate(config.links):
        if link.name in seen:
            raise ConfigError(f"links[{i}].name: duplicate link name {link.name!r}")
        seen.add(link.name)
        try:
            parse_link_url(link.url, link.baud)
        except LinkUrlError as exc:
            raise ConfigError(f"links[{i}].url: {exc}") from None
    try:
        config.endpoints()
    except EndpointError as exc:
        raise ConfigError(f"out: {exc}") from None
    if config.log_level not in LOG_LEVELS:
        raise ConfigError(f"log_level: expected one of {', '.join(LOG_LEVELS)}")
    for section in (config.recorder, config.station):
        for f in dataclasses.fields(section):
            value = getattr(section, f.name)
            if isinstance(value, float | int) and not isinstance(value, bool) and not value > 0:
                name = type(section).__name__.removesuffix("Config").lower()
                raise ConfigError(f"{name}.{f.name}: must be positive, got {value}")
    sysid = config.station.vehicle_sysid
    if sysid is not None and not 1 <= sysid <= SYSID_MAX:
        raise ConfigError(f"station.vehicle_sysid: a MAVLink system id is 1-255, got {sysid}")
    config.mission.mission_config("ardupilot", "setpoints", config.station.heartbeat_timeout_s)
    return config


def config_from_dict(table: dict[str, Any]) -> Config:
    """A checked Config from a parsed TOML document."""
    table = dict(table)
    mission = table.pop("mission", {})
    if not isinstance(mission, dict):
        raise ConfigError("mission: expected a table")
    config = build_table(Config, table, "")
    return _check(dataclasses.replace(config, mission=mission_settings(mission)))


def load_config(path: str | Path | None) -> Config:
    """The file's configuration (defaults for None); ``ConfigError`` names what is wrong."""
    if path is None:
        return Config()
    try:
        with open(path, "rb") as fh:
            table = tomllib.load(fh)
    except OSError as exc:
        raise ConfigError(f"cannot read config {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config {path}: {exc}") from None
    try:
        return config_from_dict(table)
    except ConfigError as exc:
        raise ConfigError(f"config {path}: {exc}") from None


# --- command-line options ----------------------------------------------------------------------


def add_config_arguments(
    parser: argparse.ArgumentParser, *, links: bool = True, database: bool = True
) -> None:
    """The shared options: ``--config``, and (by default) links, ``--baud``, ``--db``."""
    parser.add_argument("--config", metavar="FILE", help="TOML configuration file")
    if links:
        parser.add_argument(
            "--platform",
            metavar="URL",
            action="append",
            help="platform link URL (repeat for more); replaces the file's platform links",
        )
        parser.add_argument(
            "--vehicle",
            metavar="URL",
            help="vehicle (MAVLink) link URL; replaces the file's vehicle links",
        )
        parser.add_argument(
            "--baud",
            type=int,
            metavar="N",
            help="baud rate for serial devices given without one (default 57600)",
        )
    if database:
        parser.add_argument("--db", metavar="URL", help="database URL (SQLAlchemy)")
    parser.add_argument("--log-level", choices=LOG_LEVELS, help="log level")


def add_recorder_arguments(parser: argparse.ArgumentParser) -> None:
    """The recorder's limits, for the commands that record (log, bridge, console)."""
    parser.add_argument(
        "--max-backlog-rows",
        type=int,
        metavar="N",
        help="rows that may wait for the database before the oldest are shed (200000)",
    )
    parser.add_argument(
        "--max-backlog-s",
        type=float,
        metavar="S",
        help="seconds of rows that may wait for the database before the oldest are shed (60)",
    )


def _check_recorder_options(args: argparse.Namespace) -> None:
    for key in ("max_backlog_rows", "max_backlog_s"):
        value = getattr(args, key, None)
        if value is not None and not value > 0:
            raise ConfigError(f"--{key.replace('_', '-')}: must be positive, got {value}")


def _cli_links(role: Role, urls: list[str], baud: int | None) -> list[LinkSpec]:
    out = []
    for i, url in enumerate(urls):
        name = role if i == 0 else f"{role}{i + 1}"
        try:
            parsed = parse_link_url(url, baud)
        except LinkUrlError as exc:
            raise ConfigError(f"--{role}: {exc}") from None
        out.append(LinkSpec(name, url, role, baud if parsed.kind == "serial" else None))
    return out


def apply_overrides(config: Config, args: argparse.Namespace) -> Config:
    """Command-line options over the file's values."""
    links = list(config.links)
    baud = getattr(args, "baud", None)
    given: list[tuple[Role, list[str]]] = []
    if getattr(args, "platform", None):
        given.append(("platform", list(args.platform)))
    if getattr(args, "vehicle", None):
        given.append(("vehicle", [args.vehicle]))
    for role, urls in given:
        links = [lk for lk in links if lk.role != role]
        links += _cli_links(role, urls, baud)
    _check_recorder_options(args)
    values: dict[str, Any] = {"links": tuple(links)}
    for section, key, dest in OPTION_KEYS:
        value = getattr(args, dest, None)
        if value is None or value == "":
            continue
        if not section:
            values[key] = value
            continue
        table = values.get(section, getattr(config, section))
        values[section] = dataclasses.replace(table, **{key: value})
    values["mission"] = cli_mission(config.mission, args)
    if getattr(args, "out", None):
        values["out"] = tuple(OutConfig(url) for url in args.out)
    return _check(dataclasses.replace(config, **values))


def config_from_args(args: argparse.Namespace) -> Config:
    """The effective configuration: ``--config`` file, then the options over it."""
    return apply_overrides(load_config(getattr(args, "config", None)), args)


# --- writing TOML --------------------------------------------------------------------------


def _toml_table(obj: Any) -> list[str]:
    return [
        f"{f.name} = {toml_value(getattr(obj, f.name))}"
        for f in dataclasses.fields(obj)
        if getattr(obj, f.name) is not None
    ]


def to_toml(config: Config) -> str:
    """The configuration as a TOML document that ``load_config`` reads back equal."""
    lines = [f"log_level = {toml_value(config.log_level)}"]
    for name in ("database", "recorder", "station", "pilot", "router"):
        lines += ["", f"[{name}]", *_toml_table(getattr(config, name))]
    lines += ["", *mission_toml(config.mission)]
    for link in config.links:
        lines += ["", "[[links]]", *_toml_table(link)]
    for out in config.out:
        lines += ["", "[[out]]", *_toml_table(out)]
    return "\n".join(lines) + "\n"


__all__ = [
    "ENV_DB",
    "LOG_LEVELS",
    "OPTION_KEYS",
    "ROLES",
    "Config",
    "ConfigError",
    "DatabaseConfig",
    "LinkSpec",
    "PilotSettings",
    "RecorderConfig",
    "RouterSettings",
    "StationConfig",
    "add_config_arguments",
    "add_recorder_arguments",
    "apply_overrides",
    "config_from_args",
    "config_from_dict",
    "load_config",
    "to_toml",
]
