# docs/model.md §8.3(e): straight braking from 100 km/h. PI off at t = 0 (open-loop torque 0),
# friction brakes ramp to (520, 520, 350, 350) N m over 0.2 s; the run ends below 5 m/s.
name: braking_split_mu
description: Straight split-mu braking from 100 km/h, left dry, right mu 0.5 (docs/model.md §8.3e)
maneuver:
  speed_m_s: 27.77777777777778
  steer: {kind: constant, angle_deg: 0.0}
  speed_control_off_s: 0.0
  open_loop_torque_nm: 0.0
  brake: {torque_nm: [520.0, 520.0, 350.0, 350.0], start_s: 0.0, ramp_s: 0.2}
  stop_below_speed_m_s: 5.0
road: {mu_per_wheel: [1.0, 0.5, 1.0, 0.5]}
time: {start_s: -1.0, end_s: 10.0}
integrator: {method: rk4, dt: 0.0002}
initial: {method: trim}
record: {rate_hz: 1000}
metrics: {fault_time_s: 0.0}
