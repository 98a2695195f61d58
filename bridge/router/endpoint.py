"""An endpoint: a link URL for another ground station, with the router's options.

``parse_endpoint("udpout:127.0.0.1:14550?types=HEARTBEAT,GLOBAL_POSITION_INT&readonly=1",
"out1")`` -> ``EndpointSpec``. The router's options are taken off the URL, the rest stays the
link's (``peer=`` and ``repin=`` on a listener, ``bridge.links.url``):

- ``types=A,B,...``: only these MAVLink messages go to the endpoint (mavlink-router's
  ``AllowMsgIdOut``); names of the ardupilotmega dialect, checked here;
- ``readonly=1``: what the endpoint sends is dropped and counted (it only watches);
- ``control=1``: while the mission flies, its commands that move or disarm the helicopter pass
  (the safety pilot's ground station); without it they are refused;
- ``name=NAME``: the link's name (default ``out1``, ``out2``...);
- ``key=FILE``: the endpoint's own MAVLink 2 signing key (a key file as ``--signing-key``
  reads it, ``bridge.signing``): what it sends must verify against that key (unsigned or
  badly signed frames are dropped and counted by its parser), and what goes to it is signed
  with it (``bridge.router.signer``); without it the endpoint is unsigned. The vehicle link
  keeps its own signing whatever the endpoints have.

A bad endpoint raises ``EndpointError`` (a ``ValueError``), one line. ``OutConfig`` is a
``[[out]]`` table of the configuration file, ``endpoints_of(outs)`` their specs, and
``add_out_arguments(parser)`` the command line's ``--out URL``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Final

from bridge.links.url import LinkUrlError, parse_link_url

PLATFORM_SYSID: Final = 17  # ArduPilot's ship-landing documentation's beacon
ROUTER_OPTIONS: Final = ("types", "readonly", "control", "name", "key")
FLAGS: Final = {"1": True, "true": True, "yes": True, "0": False, "false": False, "no": False}


class EndpointError(ValueError):
    """An endpoint URL that cannot be used; one line."""


@dataclass(frozen=True, slots=True)
class EndpointSpec:
    """One endpoint: its link's name and URL (router options removed) and the options."""

    name: str
    url: str
    types: frozenset[str] | None = None  # None: every message
    readonly: bool = False
    control: bool = False
    signing_key: bytes | None = field(default=None, repr=False)  # None: unsigned


def _flag(text: str, key: str, value: str) -> bool:
    if value.lower() not in FLAGS:
        raise EndpointError(f"endpoint {text!r}: {key}={value!r} is not 1 or 0")
    return FLAGS[value.lower()]


def _types(text: str, value: str) -> frozenset[str]:
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    known = {m.msgname for m in mavlink.mavlink_map.values()}
    names = [n.strip().upper() for n in value.split(",") if n.strip()]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        why = f"unknown message {unknown[0]!r}" if unknown else "no message named"
        raise EndpointError(f"endpoint {text!r}: types= {why}")
    return frozenset(names)


def _split(text: str) -> tuple[str, dict[str, str]]:
    """The link's URL (its own options kept) and the router's options."""
    base, sep, query = text.partition("?")
    if not sep:
        return text, {}
    ours: dict[str, str] = {}
    theirs = []
    for item in query.split("&"):
        key, _, value = item.partition("=")
        if key not in ROUTER_OPTIONS:
            theirs.append(item)
        elif key in ours:
            raise EndpointError(f"endpoint {text!r}: option {key}= given twice")
        else:
            ours[key] = value
    return (base + "?" + "&".join(theirs) if theirs else base), ours


def _key(text: str, path: str) -> bytes:
    from bridge.signing import KeyError_, load_key

    if not path:
        raise EndpointError(f"endpoint {text!r}: key= names no key file")
    try:
        return load_key(path)
    except KeyError_ as exc:
        raise EndpointError(f"endpoint {text!r}: {exc}") from None


def parse_endpoint(text: str, name: str, key_file: str | None = None) -> EndpointSpec:
    """The endpoint ``text`` (a link URL with the router's options), named ``name`` unless
    it says ``name=``, signed with ``key_file`` unless it says ``key=``."""
    url, options = _split(text.strip())
    try:
        parse_link_url(url)
    except LinkUrlError as exc:
        raise EndpointError(f"endpoint: {exc}") from None
    types = _types(text, options["types"]) if "types" in options else None
    readonly = _flag(text, "readonly", options.get("readonly", "0"))
    control = _flag(text, "control", options.get("control", "0"))
    if readonly and control:
        raise EndpointError(f"endpoint {text!r}: readonly=1 and control=1 exclude each other")
    own = options.get("name", name)
    if not own:
        raise EndpointError(f"endpoint {text!r}: name= is empty")
    path = options.get("key", key_file)
    key = _key(text, path) if path is not None else None
    return EndpointSpec(own, url, types, readonly, control, key)


@dataclass(frozen=True, slots=True)
class OutConfig:
    """One ``[[out]]`` table of the configuration file: ``url`` (with the router's options)
    and an optional ``name`` (else ``out1``, ``out2``...)."""

    url: str  # the endpoint's link URL, with the router's options after ``?``
    name: str | None = None  # its name in statistics and the recording (else out1, out2...)
    #: its own MAVLink 2 key file: it must sign with it, and is signed to (else unsigned; as key=)
    signing_key: str | None = None


def endpoints_of(outs: tuple[OutConfig, ...]) -> tuple[EndpointSpec, ...]:
    """The endpoints of the ``[[out]]`` tables (or ``--out`` options); ``EndpointError``."""
    specs: list[EndpointSpec] = []
    for i, out in enumerate(outs):
        spec = parse_endpoint(out.url, out.name or f"out{i + 1}", out.signing_key)
        if any(s.name == spec.name for s in specs):
            raise EndpointError(f"endpoint {out.url!r}: the name {spec.name!r} is used twice")
        specs.append(spec)
    return tuple(specs)


def add_out_arguments(parser: Any) -> None:
    """``--out URL`` (repeatable), for ``deckhand log``, ``bridge`` and ``console``."""
    parser.add_argument(
        "--out", metavar="URL", action="append",
        help="another ground station on the vehicle's traffic (repeat for more): a link URL "
        "with ?types=A,B&readonly=1&control=1&name=N&key=FILE (its own signing key); "
        "replaces the file's [[out]] tables",
    )  # fmt: skip
    parser.add_argument(
        "--platform-sysid", type=int, metavar="N", default=PLATFORM_SYSID,
        help="the platform's own MAVLink system id, its beacon to the --out endpoints "
        f"(default {PLATFORM_SYSID}; 0: none)",
    )  # fmt: skip
    parser.add_argument(
        "--beacon-to-vehicle", action="store_true", default=None,
        help="send the platform's beacon to the vehicle link too, for ArduPilot FOLLOW "
        "(FOLL_SYSID = --platform-sysid); with or without --out",
    )  # fmt: skip


def platform_sysid_of(args: Any) -> int | None:
    """``--platform-sysid``: 1-255, or None for 0 (no beacon); ``EndpointError`` else."""
    value = getattr(args, "platform_sysid", PLATFORM_SYSID)
    if not 0 <= value <= 255:
        raise EndpointError(
            f"--platform-sysid: a MAVLink system id is 1-255 (0: none), got {value}"
        )
    return value or None
