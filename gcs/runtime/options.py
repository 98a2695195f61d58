"""The runtime's configuration from the command line of ``deckhand bridge`` and ``console``.

``add_mission_arguments`` adds the mission's options (mode, flavour, and every ``[mission]``
key: ``bridge.config_mission.add_mission_options``) and the pilot's (``--backend``,
``--signing-key``, ``--fault-action``, ``--follow-beacon``, ``--vehicle-sysid``:
``bridge.pilot.options``; the last reaches the station through the configuration) and ``--out
URL`` (the router's endpoints, ``bridge.router``); ``runtime_config(args, config, source=...)``
turns the parsed options and the loaded configuration into the ``RuntimeConfig`` of one
station, one recording (mission events included) and the pilot flying with the newest survey
saved in the database. What cannot be run raises ``RuntimeConfigError`` (the front end's usage
error). Light to import: the command line's ``--help`` imports it.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Literal

from bridge.config import add_config_arguments, add_recorder_arguments
from bridge.config_mission import MissionSettings, add_mission_options, cli_mission
from bridge.pilot.options import add_pilot_arguments
from bridge.router.endpoint import add_out_arguments
from bridge.station.vehicle_state import HEARTBEAT_TIMEOUT_S

if TYPE_CHECKING:
    from bridge.config import Config
    from bridge.mission import MissionConfig
    from bridge.station.link_spec import LinkSpec
    from gcs.runtime.core import RuntimeConfig

#: --mode -> the flavour it implies (follow: either autopilot's own follow mode)
MODES: dict[str, str | None] = {"guided": "ardupilot", "offboard": "px4", "follow": None}


def add_mission_arguments(p: argparse.ArgumentParser) -> None:
    """Links, database, and how the mission flies (shared by the bridge and the console)."""
    add_config_arguments(p)
    add_recorder_arguments(p)
    add_out_arguments(p)
    p.add_argument("--mode", choices=tuple(MODES),
                   help="guided (ArduPilot), offboard (PX4), or follow (the autopilot's own "
                   "FOLLOW / AUTO.FOLLOW_TARGET fed FOLLOW_TARGET)")  # fmt: skip
    p.add_argument("--flavor", choices=("ardupilot", "px4"), help="the autopilot's rules")
    add_mission_options(p)
    add_pilot_arguments(p)


def flavor_of(args: argparse.Namespace) -> str:
    """The flavour from --flavor and --mode, which must agree."""
    from gcs.runtime.core import RuntimeConfigError

    by_mode = MODES.get(args.mode) if args.mode else None
    if args.flavor and by_mode and args.flavor != by_mode:
        raise RuntimeConfigError(f"--mode {args.mode} is not a mode of {args.flavor}")
    return str(args.flavor or by_mode or "ardupilot")


def links_of(config: Config, command: str) -> tuple[LinkSpec, LinkSpec]:
    """The first platform link and the vehicle link of ``config`` (both must be there)."""
    from gcs.runtime.core import RuntimeConfigError

    platform = [lk for lk in config.links if lk.role == "platform"]
    vehicle = [lk for lk in config.links if lk.role == "vehicle"]
    if not platform or not vehicle:
        raise RuntimeConfigError(
            f"the {command} needs both links: give --platform URL and --vehicle URL"
        )
    return platform[0], vehicle[0]


def mission_config(
    args: argparse.Namespace,
    flavor: str,
    platform_baud: int | None = None,
    heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S,
    settings: MissionSettings | None = None,
) -> MissionConfig:
    """The mission as the file's ``[mission]`` (``settings``) and the options over it set it
    up (``platform_baud`` None and none given: the runtime takes the platform link's own;
    ``heartbeat_timeout_s`` the station's, so the mission and the vehicle state call the
    vehicle lost at the same moment). ``ConfigError`` for a value the mission refuses."""
    given = cli_mission(settings or MissionSettings(), args)
    if platform_baud is not None:
        given = given.with_values({"platform_baud": platform_baud})
    return given.mission_config(
        "px4" if flavor == "px4" else "ardupilot",
        "follow" if getattr(args, "mode", None) == "follow" else "setpoints",
        heartbeat_timeout_s,
    )


def runtime_config(
    args: argparse.Namespace, config: Config, *, source: str, status_interval_s: float = 5.0
) -> RuntimeConfig:
    """The runtime the bridge and the console run: links, station, recording and pilot."""
    from bridge.pilot.config import PilotConfig
    from bridge.pilot.options import ChoiceError, mavsdk_url, pilot_choice
    from gcs.runtime.core import PilotSettings, RecordingSettings, RuntimeConfig, RuntimeConfigError

    platform, vehicle = links_of(config, source)
    flavor = flavor_of(args)
    try:
        choice = pilot_choice(args, flavor)
        if choice.backend == "mavsdk":
            mavsdk_url(vehicle.url, vehicle.baud)  # MAVSDK can open it (the runtime will)
    except ChoiceError as e:
        raise RuntimeConfigError(str(e)) from None
    pilot = PilotConfig(
        platform_link=platform.name, vehicle_link=vehicle.name,
        follow_beacon=choice.follow_beacon, signing_key=choice.signing_key,
        fault_action=config.pilot.fault_action,
    )  # fmt: skip
    backend: Literal["pymavlink", "mavsdk"] = (
        "mavsdk" if choice.backend == "mavsdk" else "pymavlink"
    )
    if (config.out or config.router.beacon_to_vehicle) and backend == "mavsdk":
        what = "--out" if config.out else "--beacon-to-vehicle"
        raise RuntimeConfigError(
            f"{what} needs the pymavlink backend: MAVSDK holds the vehicle link"
        )
    return RuntimeConfig(
        links=config.links,
        station=config.station,
        recording=RecordingSettings(source, config.recorder, status_interval_s=status_interval_s),
        pilot=PilotSettings(
            mission_config(args, flavor, None, config.station.heartbeat_timeout_s, config.mission),
            pilot,
            backend,
        ),
        endpoints=config.endpoints(),
        platform_sysid=_platform_sysid(args),
        beacon_to_vehicle=config.router.beacon_to_vehicle,
    )


def _platform_sysid(args: argparse.Namespace) -> int | None:
    from bridge.router.endpoint import EndpointError, platform_sysid_of
    from gcs.runtime.core import RuntimeConfigError

    try:
        return platform_sysid_of(args)
    except EndpointError as e:
        raise RuntimeConfigError(str(e)) from None
