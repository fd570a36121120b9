"""Base exceptions shared by the stack; each package subclasses :class:`MMError`."""


class MMError(Exception):
    """Base of every error this project raises on purpose."""


class InvalidParameter(MMError, ValueError):
    """A parameter value is out of range or inconsistent; the message says what would be valid."""
