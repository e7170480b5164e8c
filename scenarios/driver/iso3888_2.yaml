# docs/model.md §15.3: ISO 3888-2 double lane change at 60 km/h with the driver; the brake
# fault on RL strikes at the lane-change entry (the end of gate A, t_lc = 0).
name: driver/iso3888_2
description: ISO 3888-2 double lane change at 60 km/h with driver, brake fault on RL at gate A exit (docs/model.md 15.3)
maneuver:
  speed_m_s: 16.666666666666668
  steer: {kind: constant, angle_deg: 0.0}
road: {mu: 1.0}
fault: {kind: brake, wheels: [RL], onset_s: 0.0, torque_nm: 255.0}
driver: {path: iso3888_2, lane_change_s: 0.0, reaction_s: 1.0}
time: {start_s: -2.0, end_s: 5.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: preroll, duration_s: 20.0, dt: 0.001}
record: {rate_hz: 100}
