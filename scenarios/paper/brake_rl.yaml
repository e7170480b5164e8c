# docs/model.md §8.1(b): steady cornering, brake fault on RL at t = 0 (255 N m at the wheel,
# i.e. T_f = -255/7 N m at the motor).
name: paper/brake_rl
description: Brake fault on RL during steady cornering (docs/model.md §8.1b)
maneuver:
  speed_m_s: 13.9
  steer: {kind: constant, angle_deg: 74.0}
road: {mu: 1.0}
fault: {kind: brake, wheels: [RL], onset_s: 0.0, torque_nm: 255.0}
time: {start_s: -1.0, end_s: 3.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: trim}
record: {rate_hz: 1000}
