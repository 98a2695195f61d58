"""How the pilot reaches the helicopter, from the command line: backend, mode, signing.

``add_pilot_arguments(parser)`` adds ``--backend pymavlink|mavsdk``, ``--signing-key FILE``,
``--follow-beacon``, ``--vehicle-sysid N`` (the one MAVLink system to fly, else the first
autopilot heard; ``bridge.config`` puts it in ``station.vehicle_sysid``) and ``--fault-action
hold|return|land`` (read with the config file: ``bridge.config``). ``--mode`` itself, with
``follow`` among its values, is the mission's option. ``pilot_choice(args, flavor)`` checks them
together and reads the key, raising ``ChoiceError`` with one line for a combination that cannot
work (MAVSDK's Python binding has no MAVLink signing, and no FOLLOW_TARGET sender);
``mavsdk_url(url)`` turns a deckhand link URL into MAVSDK's connection URL.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Literal

from bridge.backends.base import NO_SIGNING
from bridge.config import SYSID_MAX
from bridge.links.url import LinkUrlError, parse_link_url
from bridge.signing import KeyError_, load_key

BackendName = Literal["pymavlink", "mavsdk"]


class ChoiceError(ValueError):
    """A backend, mode or key that cannot be used; the message is one line."""


@dataclass(frozen=True, slots=True)
class PilotChoice:
    """The vehicle side the command line asks for."""

    backend: BackendName = "pymavlink"
    follow: bool = False
    signing_key: bytes | None = None
    follow_beacon: bool = False


def vehicle_sysid(text: str) -> int:
    """``--vehicle-sysid``'s value: a MAVLink system id, 1-255."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= SYSID_MAX:
        raise argparse.ArgumentTypeError(f"a MAVLink system id is 1-255, got {text!r}")
    return value


def add_pilot_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--backend",
        choices=("pymavlink", "mavsdk"),
        default="pymavlink",
        help="autopilot library: pymavlink (default) or mavsdk (PX4, offboard)",
    )
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="sign the vehicle link with this MAVLink 2 key (pymavlink only)",
    )
    p.add_argument(
        "--fault-action",
        choices=("hold", "return", "land"),
        help="the safe state after an internal fault or a refused set-point "
        "(default hold, or the config file's pilot.fault_action)",
    )
    p.add_argument(
        "--follow-beacon",
        action="store_true",
        help="follow mode: also send GLOBAL_POSITION_INT as a target beacon",
    )
    p.add_argument(
        "--vehicle-sysid",
        type=vehicle_sysid,
        metavar="N",
        help="fly only MAVLink system N (default: the first autopilot heard); "
        "others are counted and raise one alarm each",
    )


def pilot_choice(args: argparse.Namespace, flavor: str) -> PilotChoice:
    """The checked choice; ``ChoiceError`` for what cannot work together."""
    backend: BackendName = "mavsdk" if getattr(args, "backend", None) == "mavsdk" else "pymavlink"
    follow = getattr(args, "mode", None) == "follow"
    key_file = getattr(args, "signing_key", None)
    if backend == "mavsdk":
        if key_file:
            raise ChoiceError(NO_SIGNING)
        if follow:
            raise ChoiceError("--mode follow is flown through --backend pymavlink (FOLLOW_TARGET)")
        if flavor != "px4":
            raise ChoiceError("--backend mavsdk is for PX4: use --mode offboard or --flavor px4")
    try:
        key = load_key(key_file) if key_file else None
    except KeyError_ as e:
        raise ChoiceError(str(e)) from None
    beacon = bool(getattr(args, "follow_beacon", False))
    return PilotChoice(backend, follow, key, beacon)


def mavsdk_url(url: str, baud: int | None = None) -> str:
    """MAVSDK's connection URL for a link URL (udp listen, udpout, tcp client, serial)."""
    try:
        u = parse_link_url(url, baud)
    except LinkUrlError as e:
        raise ChoiceError(str(e)) from None
    if u.kind == "serial":
        return f"serial://{u.device}:{u.baud}"
    if u.peer_host is not None or u.repin_s is not None:
        raise ChoiceError(f"MAVSDK opens {url!r} itself and cannot pin its peer (peer=, repin=)")
    forms = {"udp": "udpin", "udpout": "udpout", "tcp": "tcpout", "tcpin": "tcpin"}
    scheme = forms.get(u.kind)
    if scheme is None:
        raise ChoiceError(f"MAVSDK cannot open {url!r}")
    return f"{scheme}://{u.host}:{u.port}"
