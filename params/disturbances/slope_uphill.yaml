# The floor rises 5 deg towards +x (walking forward is uphill); done by tilting gravity.
slope_deg: 5.0
slope_direction_deg: 0.0
