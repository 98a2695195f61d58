"""One error family for the platform link."""


class ProtocolError(Exception):
    """Base of every error the protocol package raises."""


class EncodeError(ProtocolError, ValueError):
    """A value does not fit its wire field; ``field`` names it."""

    def __init__(self, field: str, value: object, reason: str) -> None:
        super().__init__(f"{field}={value!r}: {reason}")
        self.field = field
        self.value = value
        self.reason = reason
