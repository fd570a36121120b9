"""``CartPusherParams``: the cart_pusher node's parameters (cart assumptions: docs/errata.md#cart-model).

The defaults match the simulated cart (docs/mm_sim_bridge.md, docs/mm_cart_pushing.md#cart-numbers):
its frame is the fixed-wheel axle midpoint, the centre of mass 0.445 m behind it, the yaw inertia
5.03 kg m^2 about the centre of mass, so 13.94 kg m^2 about the axle midpoint (the I_c of
theta_c'' = L f2 / I_c, :attr:`CartPusherParams.cart_yaw_inertia_axle_kgm2`).
"""
from __future__ import annotations

import dataclasses

from mm_common.errors import InvalidParameter
from mm_common.param_fields import float_field

from .cart_model import CartModelParams

_f = float_field
_CART = CartModelParams()


@dataclasses.dataclass(frozen=True)
class CartPusherParams:
    cart_mass_kg: float = _f(_CART.mass_kg, 'cart mass m_c (the text\'s 45 kg) [kg]')
    handle_to_axle_m: float = _f(_CART.handle_to_axle_m,
                                 'L: distance from the handle to the fixed-wheel axle midpoint [m]')
    cart_width_m: float = _f(_CART.width_m, 'cart deck width (the laser sees its box) [m]')
    cart_com_behind_axle_m: float = _f(_CART.com_behind_axle_m,
                                       'd: centre of mass behind the axle midpoint [m]')
    cart_yaw_inertia_com_kgm2: float = _f(_CART.yaw_inertia_com_kgm2,
                                          'cart yaw inertia about its centre of mass [kg m^2] '
                                          '(about the axle midpoint: this + m d^2)')
    laser_timeout_s: float = _f(0.5, 'stale /scan after this long [s]')
    wrist_ft_timeout_s: float = _f(0.05, 'stale /wrist_ft after this long [s]')

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not v > 0.0:
                raise InvalidParameter(f'{f.name} must be > 0, got {v}')
        if self.cart_com_behind_axle_m > self.handle_to_axle_m:
            raise InvalidParameter(
                f'cart_com_behind_axle_m ({self.cart_com_behind_axle_m}) must not exceed '
                f'handle_to_axle_m ({self.handle_to_axle_m}): the centre of mass lies between '
                f'the axle and the handle')

    @property
    def cart_yaw_inertia_axle_kgm2(self) -> float:
        """I_c about the axle midpoint, I_com + m d^2 [kg m^2]."""
        return self.cart_yaw_inertia_com_kgm2 + self.cart_mass_kg * self.cart_com_behind_axle_m ** 2

    def cart_model_params(self, **overrides) -> CartModelParams:
        """The cart numbers for :mod:`mm_cart_pushing.cart_model` (friction: its defaults)."""
        kw = dict(mass_kg=self.cart_mass_kg, handle_to_axle_m=self.handle_to_axle_m,
                  width_m=self.cart_width_m, com_behind_axle_m=self.cart_com_behind_axle_m,
                  yaw_inertia_com_kgm2=self.cart_yaw_inertia_com_kgm2)
        kw.update(overrides)
        return CartModelParams(**kw)
