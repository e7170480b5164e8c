# ISO 4138 steady-state circular driving, constant-radius method (docs/model.md, ISO 4138
# section): steady states on a 100 m circle at speed steps giving a_y = 0.5, 0.75, .., 5 m/s^2,
# each the trim at the steering-wheel angle that holds the circle; the understeer gradient is
# the slope of the road-wheel angle over a_y in 1-4 m/s^2, beside the trims' K_us and the
# linear bicycle value.
name: maneuvers/iso4138
description: ISO 4138 constant-radius (100 m) steady-state circular driving, understeer gradient
maneuver:
  kind: iso4138
  speed_m_s: 10.0
  steer: {kind: constant, angle_deg: 0.0}
road: {mu: 1.0}
time: {start_s: -1.0, end_s: 1.0}
