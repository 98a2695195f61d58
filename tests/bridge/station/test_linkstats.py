"""Link statistics: rates over a sliding window, loss from sequence gaps, errors, age."""

from __future__ import annotations

import pytest
from mav_helpers import Sender, targets

from bridge.linkstats import LinkStats, loss_pct
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import LinkSpec, Station
from protocol import encode


def test_rates_over_the_sliding_window() -> None:
    stats = LinkStats("p", "platform", window_s=5.0)
    for k in range(200):  # 20 Hz for 10 s, 57 bytes each
        t = k * 0.05
        stats.on_bytes(57, t)
        stats.on_message("TARGETS", t)
        if k % 4 == 0:
            stats.on_message("STATUS", t)
    snap = stats.snapshot(10.0)
    assert snap.rates_hz["TARGETS"] == pytest.approx(20.0, rel=0.02)
    assert snap.rates_hz["STATUS"] == pytest.approx(5.0, rel=0.05)
    assert snap.bytes_per_s == pytest.approx(1140.0, rel=0.02)
    assert snap.messages == 250 and snap.bytes_in == 200 * 57
    assert snap.last_message_age_s == pytest.approx(0.05)
    later = stats.snapshot(30.0)  # nothing for 20 s: rates fall to 0, age grows
    assert later.msg_rate_hz == 0.0 and later.bytes_per_s == 0.0
    assert later.last_message_age_s == pytest.approx(20.05)
    assert "p:" in later.line() and "loss 0.0%" in later.line()


def test_early_rates_are_not_inflated() -> None:
    stats = LinkStats("p")
    stats.on_message("X", 100.0)
    assert stats.snapshot(100.0).msg_rate_hz == 1.0  # one message over at least one second
    assert stats.snapshot(100.0).last_message_age_s == 0.0
    assert LinkStats("q").snapshot(0.0).last_message_age_s is None


def test_mavlink_loss_per_source_with_wrap() -> None:
    stats = LinkStats("heli", "vehicle")
    for seq in [250, 251, 253, 254, 255, 0, 3]:  # lost: 252, 1, 2
        stats.on_message("HEARTBEAT", 0.0, (1, 1), seq)
    for seq in range(10):
        stats.on_message("ATTITUDE", 0.0, (1, 2), seq)
    sources = {(s.system, s.component): s for s in stats.sources()}
    assert (sources[1, 1].received, sources[1, 1].lost) == (7, 3)
    assert sources[1, 1].loss_pct == pytest.approx(30.0)
    assert sources[1, 2].lost == 0
    snap = stats.snapshot(0.0)
    assert snap.lost == 3 and snap.loss_pct == pytest.approx(100 * 3 / 20)


def test_loss_pct_edges() -> None:
    assert loss_pct(0, 0) == 0.0 and loss_pct(1, 1) == 50.0
    with pytest.raises(ValueError, match="window_s"):
        LinkStats("x", window_s=0)


def test_platform_loss_and_errors_through_the_station() -> None:
    station = Station([LinkSpec("p", "memory:stats", "platform")])
    wire = b""
    for seq in [0, 1, 2, 5, 6, 7, 8, 9]:  # 3 and 4 lost
        wire += encode(targets(seq), seq)
    bad = bytearray(encode(targets(10), 10))
    bad[20] ^= 0xFF  # CRC error
    station.feed("p", wire + bytes(bad) + b"\xeb\x90\x7f", t=1.0)  # and a bad header
    snap = station.link_stats("p", now=1.0)
    assert snap.messages == 8 and snap.lost == 2
    assert snap.loss_pct == pytest.approx(20.0)
    assert snap.crc_errors == 1 and snap.bad_headers == 1
    assert snap.rates_hz == {"TARGETS": 8.0}
    assert not snap.up  # the memory link was never opened


def test_mavlink_loss_per_system_component_through_the_station() -> None:
    station = Station([LinkSpec("heli", "memory:stats2", "vehicle")])
    heli, camera = Sender(1, 1), Sender(1, 100)
    data = b""
    for k in range(20):
        frame = heli.heartbeat()
        if k % 5 != 4:  # every fifth lost on the way
            data += frame
        data += camera.heartbeat()
    station.feed("heli", data, t=0.0)
    snap = station.link_stats("heli", now=0.0)
    by = {(s.system, s.component): s for s in snap.sources}
    assert by[1, 1].received == 16 and by[1, 1].lost == 3  # the last loss is not yet seen
    assert by[1, 100].received == 20 and by[1, 100].lost == 0
    assert snap.loss_pct == pytest.approx(100 * 3 / 39)


def test_mavlink_parser_resyncs_inside_a_corrupt_message() -> None:
    heli = Sender(1, 1)
    good = heli.heartbeat(custom_mode=4) + heli.heartbeat(custom_mode=6)
    corrupt = bytearray(heli.heartbeat(custom_mode=5))
    corrupt[-1] ^= 0xFF  # bad CRC
    # a false magic whose claimed length would swallow the good messages after it
    fake = bytes([0xFD, 30]) + b"\x00" * 3
    parser = MavlinkParser()
    msgs = parser.feed(b"boot\r\n" + bytes(corrupt) + fake + good)
    assert [m.custom_mode for m in msgs] == [4, 6]
    assert parser.stats.crc_errors >= 1
    assert parser.stats.bytes_discarded >= len(b"boot\r\n") + len(corrupt) + len(fake)
    # one byte at a time gives the same result
    parser2 = MavlinkParser()
    out = []
    for b in b"boot\r\n" + bytes(corrupt) + fake + good:
        out += parser2.feed(bytes([b]))
    assert [m.custom_mode for m in out] == [4, 6]
