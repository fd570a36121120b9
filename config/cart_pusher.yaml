cart_pusher:
  ros__parameters:
    cart_mass_kg: 45.0
    handle_to_axle_m: 0.89
    cart_yaw_inertia_kgm2: 6.0
    laser_timeout_s: 0.5
    wrist_ft_timeout_s: 0.05
