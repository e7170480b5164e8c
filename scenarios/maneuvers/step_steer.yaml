# docs/model.md §15.5: ISO 7401 step steer at 80 km/h, as one command. delta_s is the
# steering-wheel angle at the slowly increasing steer's first a_y = 4 m/s^2 crossing; the
# step ramps to it in 0.1 s from t_s = 0 (PI active) and runs to t1 = 5 s.
name: maneuvers/step_steer
description: ISO 7401 step steer to the a_y = 4 m/s^2 angle of the slowly increasing steer, 80 km/h (docs/model.md 15.5)
maneuver:
  kind: step_steer
  speed_m_s: 22.22222222222222
  steer: {kind: constant, angle_deg: 0.0}
road: {mu: 1.0}
time: {start_s: -1.0, end_s: 5.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: preroll, duration_s: 20.0, dt: 0.001}
