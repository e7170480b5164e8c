# docs/model.md §8.2(d): single lane change, one full sine of the steering wheel
# (A = 20 deg, t_s = 0, T = 2.5 s) at 80 km/h, PI active.
name: lane_change
description: Single lane change at 80 km/h (docs/model.md §8.2d)
maneuver:
  speed_m_s: 22.22222222222222
  steer: {kind: sine, amplitude_deg: 20.0, start_s: 0.0, period_s: 2.5}
road: {mu: 1.0}
time: {start_s: -1.0, end_s: 6.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: trim}
record: {rate_hz: 1000}
metrics: {fault_time_s: 0.0}
