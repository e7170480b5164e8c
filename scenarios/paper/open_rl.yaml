# docs/model.md §8.1: steady cornering, open-circuit fault on RL at t = 0.
name: paper/open_rl
description: Open-circuit fault on RL during steady cornering (docs/model.md §8.1)
maneuver:
  speed_m_s: 13.9
  steer: {kind: constant, angle_deg: 74.0}
road: {mu: 1.0}
fault: {kind: open, wheels: [RL], onset_s: 0.0}
time: {start_s: -1.0, end_s: 3.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: trim}
record: {rate_hz: 1000}
