"""``CartPusherParams``: the cart_pusher node's parameters (cart assumptions: docs/errata.md#cart-model).

The cart-pushing capability (EKF, motion and force planning of Ch. 6) is a later issue; the node
declares these parameters, validates them, starts and shuts down cleanly, and publishes nothing yet.
The defaults match the simulated cart (docs/mm_sim_bridge.md).
"""
from __future__ import annotations

import dataclasses

from mm_common.errors import InvalidParameter
from mm_common.param_fields import float_field


_f = float_field


@dataclasses.dataclass(frozen=True)
class CartPusherParams:
    cart_mass_kg: float = _f(45.0, 'cart mass m_c (the text\'s 45 kg) [kg]')
    handle_to_axle_m: float = _f(0.89, 'L: distance from the handle to the fixed-wheel axle [m]')
    cart_yaw_inertia_kgm2: float = _f(6.0, 'I_c: cart yaw inertia about the axle midpoint [kg m^2]')
    laser_timeout_s: float = _f(0.5, 'stale /scan after this long [s]')
    wrist_ft_timeout_s: float = _f(0.05, 'stale /wrist_ft after this long [s]')

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not v > 0.0:
                raise InvalidParameter(f'{f.name} must be > 0, got {v}')
