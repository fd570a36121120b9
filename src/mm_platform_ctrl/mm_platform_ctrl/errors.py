"""Exceptions of mm_platform_ctrl (all are :class:`mm_common.errors.MMError`)."""
from mm_common.errors import InvalidParameter, MMError


class PlatformControlError(MMError):
    """Base of every error this package raises on purpose."""


class NotHurwitz(InvalidParameter, PlatformControlError):
    """A gain or pole set violates the Hurwitz conditions (2.38)-(2.39); the message says which."""


class InvalidPath(InvalidParameter, PlatformControlError):
    """A path description is inconsistent (e.g. non-positive radius, x_end <= x_start)."""


class InvalidLawSetting(InvalidParameter, PlatformControlError):
    """A law's setting is out of range (a speed-law rate, a filter time constant); the message
    says what would be valid."""


class SizeMismatch(PlatformControlError, ValueError):
    """Arrays that must have the same size do not; the message gives both sizes."""
