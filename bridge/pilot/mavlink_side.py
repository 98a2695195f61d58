"""The pilot's pymavlink side: mission commands onto the station's vehicle link.

``MavlinkSide(station, link, mav, ...)`` encodes each mission command with
``bridge.mission.command_encoder.CommandEncoder`` and sends it with ``station.send``. In follow
mode (``control="follow"``) the set-points go out as FOLLOW_TARGET (and the beacon, and PX4's
height) through ``bridge.follow.FollowEncoder``, and the follow parameters are written before
every request for the follow mode. With a signing key, everything packed on ``mav`` is signed
(``bridge.signing.sign_outgoing``), the vehicle link's parser accepts only frames signed with
the same key (a MAVLink 1 frame is refused), and ``tick(now)`` (1 Hz) keeps the signing
timestamp level with the wall clock and returns the ``SigningWatch``'s line when it changes.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.follow import Flavor, FollowConfig, FollowEncoder
from bridge.mavlink_wire import pack_next
from bridge.mission.command_encoder import CommandEncoder
from bridge.mission.commands import Command, SendSetPoint, SetMode
from bridge.signing import SigningWatch, advance_timestamp, sign_outgoing
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import Station

COMMANDS = ("COMMAND_LONG", "COMMAND_INT")


class MavlinkSide:
    """Commands out on one vehicle link, signed or not, as set-points or follow targets."""

    def __init__(
        self,
        station: Station,
        link: str,
        mav: mavlink.MAVLink,
        flavor: str,
        follow: bool = False,
        beacon: bool = False,
        signing_key: bytes | None = None,
    ) -> None:
        self.station = station
        self.link = link
        self.mav = mav
        self.flavor = flavor
        self.encoder = CommandEncoder(mav, flavor)
        self.follow = follow
        self.beacon = beacon
        self.follow_encoder: FollowEncoder | None = None
        self.sent: dict[str, int] = {}
        self.send_failures = 0
        self.signing = signing_key is not None
        self.watch = SigningWatch(signing=self.signing)
        self.parser: MavlinkParser | None = None
        self._problem: str | None = None
        if link in station.links:
            parser = station.decoder(link)
            self.parser = parser if isinstance(parser, MavlinkParser) else None
        if signing_key is not None:
            sign_outgoing(mav, signing_key)
            if self.parser is None:
                raise ValueError(f"link {link!r} is not a MAVLink vehicle link: cannot sign it")
            self.parser.require_signing(signing_key)

    def start(self, now: float) -> None:
        self.encoder.boot_time_s = now

    def target(self, system: int, component: int) -> None:
        self.encoder.target_system = system
        self.encoder.target_component = component

    def send(self, cmd: Command, now: float, home_alt_m: float | None) -> None:
        """Send one mission command (``home_alt_m``: the take-off point's, for follow mode)."""
        if self.follow and isinstance(cmd, SendSetPoint | SetMode):
            messages = self._follow_messages(cmd, now, home_alt_m)
        else:
            messages = self.encoder.encode(cmd, now)
        for msg in messages:
            self.send_message(msg, now)

    def _follow_messages(
        self, cmd: SendSetPoint | SetMode, now: float, home_alt_m: float | None
    ) -> list[Any]:
        enc = self._follower(home_alt_m)
        if isinstance(cmd, SetMode):
            setup = enc.setup(self.encoder.target_system) if cmd.mode == "follow" and enc else []
            return [*setup, *self.encoder.encode(cmd, now)]
        if enc is None:
            return []  # no home yet: nothing to follow (set-points begin after take-off)
        return enc.messages(cmd.setpoint)

    def _follower(self, home_alt_m: float | None) -> FollowEncoder | None:
        if self.follow_encoder is None and home_alt_m is not None:
            flavor: Flavor = "px4" if self.flavor == "px4" else "ardupilot"
            cfg = FollowConfig(flavor, home_alt_m, beacon=self.beacon,
                               target_component=self.encoder.target_component)  # fmt: skip
            self.follow_encoder = FollowEncoder(self.mav, cfg, self.encoder.boot_time_s)
        if self.follow_encoder is not None:
            self.follow_encoder.target_system = self.encoder.target_system
        return self.follow_encoder

    def send_message(self, msg: mavlink.MAVLink_message, now: float) -> None:
        name = msg.get_type()
        if self.station.send(self.link, pack_next(msg, self.mav)):
            self.sent[name] = self.sent.get(name, 0) + 1
            if name in COMMANDS:
                self.watch.command_sent(now)
        else:
            self.send_failures += 1

    def heartbeat(self, now: float) -> None:
        self.send_message(self.encoder.heartbeat(), now)

    def tick(self, now: float) -> str | None:
        """Once a second: the signing watch's line when it is new (None otherwise)."""
        if self.signing:
            advance_timestamp(self.mav)
        if self.parser is None:
            return None
        line = self.watch.observe(self.parser.signing_counts(), now)
        if line == self._problem:
            return None
        self._problem = line
        return line

    def problem(self) -> str | None:
        return self._problem
