# Servos at a third of their stiffness (kp / 3, kv / sqrt(3): the same damping ratio).
kp_scale: 0.3333333
