# docs/model.md §15.4: FMVSS 126 at 80 km/h, as one command. The slowly increasing steer
# (13.5 deg/s from t_s = 0, PI active) finds A at the first a_y = 0.3 g crossing and stops
# there; then one sine with dwell (f = 0.7 Hz, dwell 0.5 s, PI off from t_s, to t_s + 4 s)
# per K = 1.5, 2.0, .., 6.5 with A_K = min(K*A, 270 deg). The procedure sets each run's
# steering, speed control and end time (maneuver.steer and time.end_s are not used).
name: maneuvers/fmvss126
description: FMVSS 126 sine with dwell series from the slowly increasing steer, 80 km/h (docs/model.md 15.4)
maneuver:
  kind: fmvss126
  speed_m_s: 22.22222222222222
  steer: {kind: constant, angle_deg: 0.0}
road: {mu: 1.0}
time: {start_s: -1.0, end_s: 4.0}
integrator: {method: rk4, dt: 0.001}
initial: {method: preroll, duration_s: 20.0, dt: 0.001}
