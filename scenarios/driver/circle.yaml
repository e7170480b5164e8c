# docs/model.md §15.2: the paper's steady cornering (74 deg at 13.9 m/s) with the driver on the
# trim's circle; brake fault on RL at t = 0. During t_r = 1.0 s the driver holds the twin's
# (constant) steering, so r(t_f + 1 s) is the open-loop 8.1 value.
name: driver/circle
description: Steady cornering with driver on the circle, brake fault on RL (docs/model.md 15.2)
maneuver:
  speed_m_s: 13.9
  steer: {kind: constant, angle_deg: 74.0}
road: {mu: 1.0}
fault: {kind: brake, wheels: [RL], onset_s: 0.0, torque_nm: 255.0}
driver: {path: circle, reaction_s: 1.0}
time: {start_s: -1.0, end_s: 6.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: preroll, duration_s: 20.0, dt: 0.001}
record: {rate_hz: 100}
