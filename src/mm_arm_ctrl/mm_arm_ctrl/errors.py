"""Exceptions of mm_arm_ctrl: one base, subclasses whose messages say what would be valid."""
from mm_common.errors import InvalidParameter, MMError


class ArmControlError(MMError):
    """Base of every error mm_arm_ctrl raises on purpose."""


class InvalidArmParameter(InvalidParameter, ArmControlError):
    """An arm controller parameter is out of range or inconsistent."""
