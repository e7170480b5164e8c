# docs/model.md §8.4(f): full-power acceleration from 1 m/s, PI off from t0, open-loop torque
# 1000 N m on all motors (saturated by the motor map: 45 N m, 12 kW, 8000 rpm).
name: acceleration
description: Full-power acceleration, motor-map check (docs/model.md §8.4f)
maneuver:
  speed_m_s: 1.0
  steer: {kind: constant, angle_deg: 0.0}
  speed_control_off_s: 0.0
  open_loop_torque_nm: 1000.0
road: {mu: 1.0}
time: {start_s: 0.0, end_s: 30.0}
integrator: {method: rk4, dt: 0.0002}
initial: {method: trim}
record: {rate_hz: 100}
metrics: {fault_time_s: 0.0}
