# Defaults of the cart_pusher node (mm_cart_pushing.params.CartPusherParams; every parameter in
# the README table). The cart numbers are the simulated cart's (docs/mm_cart_pushing.md).
cart_pusher:
  ros__parameters:
    cart_mass_kg: 45.0
    handle_to_axle_m: 0.89
    cart_width_m: 0.6
    cart_com_behind_axle_m: 0.445
    cart_yaw_inertia_com_kgm2: 5.0298      # about the COM (13.94 about the axle midpoint)
    path_type: straight
    nominal_rate_mps: 0.1
    publish_every_n: 5
    laser_timeout_s: 1.5
    wrist_ft_timeout_s: 0.05
    odom_timeout_s: 0.05
