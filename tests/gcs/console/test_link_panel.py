"""The link panel shows each link's messages refused for their values, red when there are any."""

from __future__ import annotations

import asyncio
import io
import struct

from rich.console import Console
from rich.table import Table
from rich.text import Text

from bridge.station.station import LinkSpec, Station
from gcs.console.live import StationBackend
from gcs.console.views import ConsoleView, LinkView
from gcs.console.widgets.link_panel import link_table
from protocol import Targets, encode
from protocol.crc import CRC16

PTS = tuple((32.0355 + k * 1e-5, 118.8145 - k * 1e-5) for k in range(8))


def with_nan_lat1(seq: int) -> bytes:
    """A TARGETS frame with a NaN lat1 and a CRC that is valid again."""
    body = bytearray(encode(Targets(PTS, 1.5, -0.25, 90.0), seq)[2:-2])
    body[3:11] = struct.pack("<d", float("nan"))
    return b"\xeb\x90" + bytes(body) + struct.pack("<H", CRC16(bytes(body)))


def invalid_cell(table: Table) -> Text:
    (column,) = [c for c in table.columns if c.header == "inval"]
    cell = next(iter(column.cells))
    assert isinstance(cell, Text)
    return cell


def test_the_column_is_plain_at_zero_and_red_above() -> None:
    quiet = LinkView("platform", "platform", "udp::14600", True, 20.0, 1140.0, 0.0, 0, 0.05)
    loud = LinkView("vehicle", "vehicle", "udp::14550", True, 20.0, 900.0, 0.0, 0, 0.05, 7)
    for link, text, red in [(quiet, "0", False), (loud, "7", True)]:
        cell = invalid_cell(link_table(ConsoleView(links=(link,))))
        assert (cell.plain, "red" in str(cell.style)) == (text, red)


async def test_refused_values_reach_the_link_panel_and_the_event_log() -> None:
    station = Station(
        [
            LinkSpec("platform", "udp:127.0.0.1:0", "platform"),
            LinkSpec("vehicle", "udp:127.0.0.1:0", "vehicle"),
        ]
    )
    async with station:
        backend = StationBackend(station)
        backend.start()
        station.feed("platform", encode(Targets(PTS, 1.5, -0.25, 90.0), 1) + with_nan_lat1(2))
        while not backend.events:  # the console's consumer takes the link event
            await asyncio.sleep(0)
        view = backend.view()
        await backend.stop()
    platform, vehicle = view.links
    assert (platform.invalid_values, vehicle.invalid_values) == (1, 0)
    table = link_table(view)
    assert invalid_cell(table).plain == "1" and table.columns[-1].header == "age"
    Console(width=80, file=io.StringIO()).print(table)  # it renders
    (line,) = backend.events
    assert "platform invalid: TARGETS seq 2: points[1].lat is nan (not finite)" in line


def test_endpoints_get_one_line_of_what_the_router_sent_and_refused() -> None:
    from gcs.console.widgets.link_panel import endpoints_line

    vehicle = LinkView("vehicle", "vehicle", "udp::14550", True, 20.0, 900.0, 0.0, 0, 0.05)
    assert endpoints_line(ConsoleView(links=(vehicle,))) is None  # no endpoint, no line
    qgc = LinkView("qgc", "endpoint", "udpout:127.0.0.1:14550", True, 1.0, 21.0, 0.0, 0, 0.5,
                   sent_per_s=24.5, refused=3)  # fmt: skip
    line = endpoints_line(ConsoleView(links=(vehicle, qgc)))
    assert line is not None and line.plain.strip() == "out qgc 24.5 msg/s refused 3"
