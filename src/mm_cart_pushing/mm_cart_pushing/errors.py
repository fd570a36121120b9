"""Exceptions of mm_cart_pushing (all are :class:`mm_common.errors.MMError`)."""
from mm_common.errors import InvalidParameter, MMError


class CartPushingError(MMError):
    """Base of every error this package raises on purpose."""


class InvalidCartParameter(InvalidParameter, CartPushingError):
    """A cart, planner or filter parameter is out of range; the message says what would be valid."""


class InvalidCartPath(InvalidParameter, CartPushingError):
    """A cart path description is inconsistent (zero-length segment, unknown kind, ...)."""
