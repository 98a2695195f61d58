"""The ``[mission]`` table: every guidance and mission parameter, in TOML and on the command line.

Its keys are the fields of ``MissionConfig`` and of the guidance inside it (``GuidanceConfig``,
its ``LinkTiming`` and its jump gate's ``GateConfig``), flattened into one table: the names
are unique across them (checked here). Their defaults are those classes' own, and the rig's
dimensions come from ``bridge.rig``, the simulators' source too: so nothing is written twice
and a field added to one of those classes is a key at once. What the mission takes elsewhere
is not a key: the flavour and control (``--flavor``, ``--mode``) and the heartbeat timeout
(``[station] heartbeat_timeout_s``). ``platform_baud`` absent means the platform link's own
(a serial link's baud; none for a network link, give it for a radio behind one)::

    [mission]
    antenna_above_deck_m = 0.6   # measured: docs/guidance.md, "Measuring the rig"
    hook_length_m = 1.0
    fix_latency_s = 0.05
    descend_speed_m_s = 0.5
    align_dwell_s = 1.0
    missing_action = "hold"

On the command line (``add_mission_options``): the measured ones and the usual knobs by name
(``--antenna-above-deck``, ``--hook-length``, ``--fix-latency``, ``--descend-speed``,
``--align-dwell``, ``--missing-action``, ``--platform-baud``), and any key with
``--set KEY=VALUE`` (repeatable; VALUE as in TOML, a bare word as a string). Options win over
the file. ``MissionSettings.mission_config(flavor, control, heartbeat_timeout_s)`` builds the
``MissionConfig``; a value that class refuses is a ``ConfigError`` naming it.
"""

from __future__ import annotations

import argparse
import dataclasses
import tomllib
import typing
from dataclasses import dataclass
from typing import Any, Final, Literal

from bridge.config_values import ConfigError, toml_value, typed_value
from bridge.guidance.gates import GateConfig
from bridge.guidance.targeting import GuidanceConfig
from bridge.guidance.track import LinkTiming
from bridge.mission.config import MissionConfig
from bridge.rig import ANTENNA_ABOVE_DECK_M, FIX_LATENCY_S, HOOK_LENGTH_M

#: Set elsewhere (the mode, the flavour, the station's heartbeat timeout) or nested.
_NOT_KEYS: Final = frozenset({"flavor", "control", "heartbeat_timeout_s", "guidance", "timing",
                              "gate"})  # fmt: skip
_SCALARS: Final = (int, float, bool, str)
_OWNERS: Final = (MissionConfig, GuidanceConfig, LinkTiming, GateConfig)


def _settable(tp: Any) -> bool:
    """A type a TOML value can give: a scalar, a choice, optional of one, a list of ints."""
    origin = typing.get_origin(tp)
    if origin is Literal or tp in _SCALARS:
        return True
    if origin is tuple:
        return typing.get_args(tp) == (int, ...)
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    return len(args) == 1 and _settable(args[0])


def _keys() -> dict[str, tuple[type, Any]]:
    """Every key: (its owner class, its type)."""
    keys: dict[str, tuple[type, Any]] = {}
    for owner in _OWNERS:
        hints = typing.get_type_hints(owner)
        for f in dataclasses.fields(owner):
            if f.name in _NOT_KEYS or not _settable(hints[f.name]):
                continue
            assert f.name not in keys, f"{f.name} is a field of two mission classes"
            keys[f.name] = (owner, hints[f.name])
    return keys


KEYS: Final = _keys()


def _defaults() -> dict[str, Any]:
    made: dict[type, Any] = {owner: owner() for owner in _OWNERS}
    out = {name: getattr(made[owner], name) for name, (owner, _) in KEYS.items()}
    out["platform_baud"] = None  # the platform link's own
    # LinkTiming's own 0 assumes nothing; a platform has a delay (the simulated one, this).
    out["fix_latency_s"] = FIX_LATENCY_S
    return out


DEFAULTS: Final = _defaults()


@dataclass(frozen=True, slots=True)
class MissionSettings:
    """The ``[mission]`` values given (by the file or the options); the rest are defaults."""

    given: tuple[tuple[str, Any], ...] = ()

    def value(self, name: str) -> Any:
        return dict(self.given).get(name, DEFAULTS[name])

    def effective(self) -> dict[str, Any]:
        """Every key with its value, given or default (None: not set, the default's meaning)."""
        return {name: self.value(name) for name in KEYS}

    def with_values(self, values: dict[str, Any]) -> MissionSettings:
        """These settings with ``values`` over them (a default given is no value given: two
        settings that fly the same mission are equal)."""
        merged = dict(self.given) | values
        kept = {k: v for k, v in merged.items() if v != DEFAULTS[k]}
        return MissionSettings(tuple(sorted(kept.items())))

    def mission_config(
        self, flavor: Literal["ardupilot", "px4"], control: Literal["setpoints", "follow"],
        heartbeat_timeout_s: float,
    ) -> MissionConfig:  # fmt: skip
        """The mission these settings describe; ``ConfigError`` for a value it refuses."""
        by_owner: dict[type, dict[str, Any]] = {owner: {} for owner in _OWNERS}
        for name, value in self.effective().items():
            by_owner[KEYS[name][0]][name] = value
        try:
            guidance = GuidanceConfig(timing=LinkTiming(**by_owner[LinkTiming]),
                                      gate=GateConfig(**by_owner[GateConfig]),
                                      **by_owner[GuidanceConfig])  # fmt: skip
            return MissionConfig(flavor=flavor, control=control, guidance=guidance,
                                 heartbeat_timeout_s=heartbeat_timeout_s,
                                 **by_owner[MissionConfig])  # fmt: skip
        except ValueError as exc:
            text = str(exc).removeprefix("mission config: ")
            raise ConfigError(f"mission: {text}") from None


def mission_settings(table: dict[str, Any]) -> MissionSettings:
    """The ``[mission]`` table, each key checked (unknown keys and wrong types refused)."""
    values: dict[str, Any] = {}
    for key, raw in table.items():
        if key not in KEYS:
            raise ConfigError(f"unknown key mission.{key}")
        values[key] = typed_value(KEYS[key][1], raw, f"mission.{key}")
    return MissionSettings().with_values(values)


def mission_toml(settings: MissionSettings) -> list[str]:
    """The ``[mission]`` table's lines, every key that has a value."""
    items = settings.effective().items()
    return ["[mission]"] + [f"{k} = {toml_value(v)}" for k, v in items if v is not None]


# --- the command line ----------------------------------------------------------------------

#: The named options: (option, key, metavar, help).
NAMED: Final = (
    ("--antenna-above-deck", "antenna_above_deck_m", "M",
     f"platform GPS antenna above the deck, metres ({ANTENNA_ABOVE_DECK_M:g})"),
    ("--hook-length", "hook_length_m", "M",
     f"hook below the helicopter's reference point, metres ({HOOK_LENGTH_M:g})"),
    ("--fix-latency", "fix_latency_s", "S",
     f"the platform's delay from GPS fix to the frame, seconds ({FIX_LATENCY_S:g})"),
    ("--descend-speed", "descend_speed_m_s", "M_S", "descent speed onto a point, m/s (0.5)"),
    ("--align-dwell", "align_dwell_s", "S", "time aligned over a point before descending (1)"),
    ("--stall-time", "stall_s", "S", "one alarm after this long without progress, seconds (60)"),
    ("--platform-baud", "platform_baud", "N",
     "baud of the platform's radio when the link is a network bridge to it (serial links use "
     "their own; for the latency compensation)"),
)  # fmt: skip


def add_mission_options(p: argparse.ArgumentParser) -> None:
    """The ``[mission]`` keys on the command line (the bridge's, the console's, config show)."""
    for option, key, metavar, text in NAMED:
        kind = int if KEYS[key][1] in (int, int | None) else float
        p.add_argument(option, dest=f"mission_{key}", type=kind, metavar=metavar, help=text)
    p.add_argument(
        "--missing-action",
        dest="mission_missing_action",
        choices=("hold", "return", "land"),
        help="what to do when targets are missing for target_missing_s (hold)",
    )
    p.add_argument("--set", dest="mission_set", action="append", default=[],
                   metavar="KEY=VALUE",
                   help="any [mission] key (repeatable): --set transit_height_m=5")  # fmt: skip


def _assignment(text: str) -> tuple[str, Any]:
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or key not in KEYS:
        known = "" if sep else " (KEY=VALUE)"
        raise ConfigError(f"--set {text}: not a [mission] key{known}; see deckhand config show")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()  # a bare word: a string (missing_action=land)
    return key, typed_value(KEYS[key][1], value, f"--set {key}")


def cli_mission(settings: MissionSettings, args: argparse.Namespace) -> MissionSettings:
    """The options over the file's ``[mission]``."""
    values = dict(_assignment(a) for a in getattr(args, "mission_set", None) or ())
    for name in (*(key for _, key, _, _ in NAMED), "missing_action"):
        given = getattr(args, f"mission_{name}", None)
        if given is not None:
            values[name] = given
    return settings.with_values(values) if values else settings
