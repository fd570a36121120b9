"""The arm's control laws, one class per variant behind :class:`ArmLaw` (see :mod:`.arm_law`)."""
from __future__ import annotations

from ..arm_state import ArmKinematics
from ..errors import InvalidArmParameter
from ..params import ArmControllerParams
from .arm_law import ArmLaw, LawGains, LawInput, LawOutput
from .dls_law import DlsLaw
from .hybrid_law import HybridLaw
from .servo_scaling_law import ServoScalingLaw
from .task_inverse_law import TaskInverseLaw

#: variant name -> law class
ARM_LAWS: dict[str, type[ArmLaw]] = {
    cls.variant: cls for cls in (HybridLaw, DlsLaw, TaskInverseLaw, ServoScalingLaw)}

__all__ = ['ARM_LAWS', 'ArmLaw', 'DlsLaw', 'HybridLaw', 'LawGains', 'LawInput', 'LawOutput',
           'ServoScalingLaw', 'TaskInverseLaw', 'make_arm_law']


def make_arm_law(params: ArmControllerParams, kin: ArmKinematics) -> ArmLaw:
    """The law of ``params.variant``, starting from rest."""
    if params.variant not in ARM_LAWS:
        raise InvalidArmParameter(f'no law for variant {params.variant!r} ({sorted(ARM_LAWS)})')
    return ARM_LAWS[params.variant](params, kin)
