"""The platform link, sans-IO: message types, encoding, decoding, geodesy and survey maths.

Nothing in this package opens a socket, reads a clock or starts a thread.
"""

from protocol.codec import encode
from protocol.decoder import Decoder
from protocol.errors import EncodeError, ProtocolError
from protocol.messages import (
    MSG_ACK,
    MSG_STATUS,
    MSG_SURVEY,
    MSG_TARGETS,
    Ack,
    Message,
    Status,
    Survey,
    Targets,
)
from protocol.stats import DecoderStats

__all__ = [
    "MSG_ACK",
    "MSG_STATUS",
    "MSG_SURVEY",
    "MSG_TARGETS",
    "Ack",
    "Decoder",
    "DecoderStats",
    "EncodeError",
    "Message",
    "ProtocolError",
    "Status",
    "Survey",
    "Targets",
    "encode",
]
