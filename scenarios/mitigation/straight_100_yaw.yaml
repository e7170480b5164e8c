# docs/model.md §15.1 with the drive controller's yaw-rate mitigation (§14.3): straight at
# 100 km/h with the driver (t_r = 1.0 s), brake fault on RL at t = 0 (255 N m at the wheel),
# detected after t_d = 0.1 s. `evdyn run` also reports the same fault without mitigation.
name: mitigation/straight_100_yaw
description: Straight at 100 km/h with driver, brake fault on RL, yaw-rate mitigation after 0.1 s (docs/model.md 14.3, 15.1)
maneuver:
  speed_m_s: 27.77777777777778
  steer: {kind: constant, angle_deg: 0.0}
road: {mu: 1.0}
fault: {kind: brake, wheels: [RL], onset_s: 0.0, torque_nm: 255.0}
driver: {path: straight, reaction_s: 1.0}
mitigation: {strategy: yaw, detect_s: 0.1}
time: {start_s: -1.0, end_s: 6.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: preroll, duration_s: 20.0, dt: 0.001}
record: {rate_hz: 100}
