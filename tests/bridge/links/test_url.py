"""Link URL parsing: every accepted form, and one-line errors that show the forms."""

from __future__ import annotations

import pytest

from bridge.links import DEFAULT_BAUD, LinkUrl, LinkUrlError, parse_link_url


@pytest.mark.parametrize(
    ("text", "kind", "host", "port", "device", "baud"),
    [
        ("serial:/dev/ttyUSB0:57600", "serial", None, None, "/dev/ttyUSB0", 57600),
        ("serial:/dev/ttyUSB0:115200", "serial", None, None, "/dev/ttyUSB0", 115200),
        ("serial:/dev/ttyUSB0", "serial", None, None, "/dev/ttyUSB0", DEFAULT_BAUD),
        ("/dev/ttyUSB0", "serial", None, None, "/dev/ttyUSB0", DEFAULT_BAUD),
        ("/dev/ttyACM1:921600", "serial", None, None, "/dev/ttyACM1", 921600),
        ("COM3", "serial", None, None, "COM3", DEFAULT_BAUD),
        ("udp:127.0.0.1:14550", "udp", "127.0.0.1", 14550, None, None),
        ("udpin:0.0.0.0:14550", "udp", "0.0.0.0", 14550, None, None),
        ("udp::14550", "udp", "0.0.0.0", 14550, None, None),
        ("udp:127.0.0.1:0", "udp", "127.0.0.1", 0, None, None),
        ("udpout:10.0.0.2:14550", "udpout", "10.0.0.2", 14550, None, None),
        ("udpout::14550", "udpout", "127.0.0.1", 14550, None, None),
        ("tcp:localhost:5760", "tcp", "localhost", 5760, None, None),
        ("tcpout:localhost:5760", "tcp", "localhost", 5760, None, None),
        ("tcpin:0.0.0.0:5760", "tcpin", "0.0.0.0", 5760, None, None),
        ("udp:[::1]:14550", "udp", "::1", 14550, None, None),
        ("memory:bus", "memory", None, None, "bus", None),
        ("  UDP:127.0.0.1:9  ", "udp", "127.0.0.1", 9, None, None),
    ],
)
def test_forms(
    text: str, kind: str, host: str | None, port: int | None, device: str | None, baud: int | None
) -> None:
    url = parse_link_url(text)
    assert (url.kind, url.host, url.port, url.device, url.baud) == (kind, host, port, device, baud)
    assert url.text == text.strip()
    assert parse_link_url(str(url)) == LinkUrl(
        url.kind, url.host, url.port, url.device, url.baud, str(url)
    )


def test_baud_argument_applies_to_a_device_without_one() -> None:
    assert parse_link_url("/dev/ttyS0", baud=115200).baud == 115200
    assert parse_link_url("serial:/dev/ttyS0", baud=9600).baud == 9600
    assert parse_link_url("serial:/dev/ttyS0:19200", baud=9600).baud == 19200
    assert parse_link_url("udp::14550", baud=9600).baud is None


def test_listener_flag() -> None:
    assert parse_link_url("udp::1").is_listener
    assert parse_link_url("tcpin::1").is_listener
    assert not parse_link_url("tcp:h:1").is_listener
    assert not parse_link_url("udpout:h:1").is_listener


@pytest.mark.parametrize(
    "text",
    [
        "",
        "   ",
        "bogus:1:2",
        "udp:127.0.0.1",
        "udp:127.0.0.1:port",
        "udp:127.0.0.1:70000",
        "udpout:127.0.0.1:0",
        "tcp:::1:5760",
        "tcp:[::1]5760",
        "serial:",
        "serial:/dev/ttyUSB0:12",
        "memory:",
        "hello",
    ],
)
def test_errors_are_one_line_with_the_forms(text: str) -> None:
    with pytest.raises(LinkUrlError) as info:
        parse_link_url(text)
    message = str(info.value)
    assert "\n" not in message
    assert "udpout:HOST:PORT" in message and "tcpin:HOST:PORT" in message
    assert isinstance(info.value, ValueError)


def test_bad_baud_argument() -> None:
    with pytest.raises(LinkUrlError, match="baud"):
        parse_link_url("/dev/ttyS0", baud=3)
