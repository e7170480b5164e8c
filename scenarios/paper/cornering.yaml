# docs/model.md §8.1(a): faultless steady cornering, the paper's calibration case and the twin of
# every faulty cornering run. 74 deg steering wheel (3.9 deg road wheel) at 13.9 m/s, dry road.
name: paper/cornering
description: Faultless steady cornering (docs/model.md §8.1a)
maneuver:
  speed_m_s: 13.9
  steer: {kind: constant, angle_deg: 74.0}
road: {mu: 1.0}
time: {start_s: -1.0, end_s: 3.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: trim}
record: {rate_hz: 1000}
metrics: {fault_time_s: 0.0}
