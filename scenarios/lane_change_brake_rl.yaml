# docs/model.md §8.2(d), faulty variant: brake fault on RL at t = 0.5 s during the lane change.
name: lane_change_brake_rl
description: Single lane change at 80 km/h with a brake fault on RL at 0.5 s (docs/model.md §8.2d)
maneuver:
  speed_m_s: 22.22222222222222
  steer: {kind: sine, amplitude_deg: 20.0, start_s: 0.0, period_s: 2.5}
road: {mu: 1.0}
fault: {kind: brake, wheels: [RL], onset_s: 0.5, torque_nm: 255.0}
time: {start_s: -1.0, end_s: 6.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: trim}
record: {rate_hz: 1000}
