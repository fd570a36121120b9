"""The base's control laws, one class per variant behind :class:`PlatformLaw`
(see :mod:`.platform_law`)."""
from __future__ import annotations

from ..errors import InvalidLawSetting
from .non_time_law import NonTimeLaw
from .platform_law import (CarLaw, MotionReference, PathTracker, PlatformLaw, VirtualSteering,
                           projection_virtual_time)
from .pure_pursuit_law import PurePursuitLaw
from .time_based_law import TimeBasedLaw

#: variant name -> law class
PLATFORM_LAWS: dict[str, type[PlatformLaw]] = {
    cls.variant: cls for cls in (NonTimeLaw, TimeBasedLaw, PurePursuitLaw)}

__all__ = ['PLATFORM_LAWS', 'CarLaw', 'MotionReference', 'NonTimeLaw', 'PathTracker',
           'PlatformLaw', 'PurePursuitLaw', 'TimeBasedLaw', 'VirtualSteering',
           'make_platform_law', 'projection_virtual_time']


def make_platform_law(params, tracker: PathTracker) -> PlatformLaw:
    """The law of ``params.variant`` (a :class:`PlatformControllerParams`) on ``tracker``."""
    if params.variant not in PLATFORM_LAWS:
        raise InvalidLawSetting(f'no law for variant {params.variant!r} ({sorted(PLATFORM_LAWS)})')
    return PLATFORM_LAWS[params.variant](tracker, params)
