# docs/model.md §8.1(c): steady cornering, torque ripple on RL at t = 0 (P = 0.05 s, T_min = -2 N m).
name: paper/ripple_rl
description: Torque ripple on RL during steady cornering (docs/model.md §8.1c)
maneuver:
  speed_m_s: 13.9
  steer: {kind: constant, angle_deg: 74.0}
road: {mu: 1.0}
fault: {kind: ripple, wheels: [RL], onset_s: 0.0, period_s: 0.05, min_torque_nm: -2.0}
time: {start_s: -1.0, end_s: 3.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: trim}
record: {rate_hz: 1000}
