# Pratt's flywheel pendulum (Pratt et al. 2006) as a LIPPFM with a massless leg.
name: point_mass_flywheel
m: 0.0
h: 0.0
Ip: 0.0
M: 70.0
H: 0.79
Iw: 8.0
g: 9.81
foot:
  toe: 0.20
  heel: 0.10
  inner: 0.05
  outer: 0.08
hip:
  torque_limit: 100.0
  angle_limit: 0.5
fall_angle: 0.5
# LQR weights (Bryson's rule, 1/(largest acceptable value)^2), tuned in
# docs/capture.md: the hip torque is made cheap (150 N m "acceptable", 1.5 x its
# 100 N m limit) so the hip saturates early in a push, near the bang-bang
# optimum; the hip angle (0.1 rad) brings the torso back before its stop.
controller:
  design: four_state
  # state [theta_a, theta_w, theta_a_dot, theta_w_dot]: 0.02 rad, 0.1 rad, 0.5 rad/s, 5 rad/s
  Q: [[2500.0, 0.0, 0.0, 0.0],
      [0.0, 100.0, 0.0, 0.0],
      [0.0, 0.0, 4.0, 0.0],
      [0.0, 0.0, 0.0, 0.04]]
  # input [tau_a, tau_w]: 60 N m, 150 N m
  R: [[2.7777777777777778e-4, 0.0],
      [0.0, 4.4444444444444447e-5]]
  # Leans towards the heel (half the toe): theta_a 0.0145 rad instead of 0.02, the
  # rest as Q. Used only while the capture DCM is behind the ankle (a piecewise-linear
  # term, docs/capture.md): backward recovery 89 % -> 100.2 % of the LP limit,
  # forward unchanged.
  Q_short_side: [[4756.242568370986, 0.0, 0.0, 0.0],
                 [0.0, 100.0, 0.0, 0.0],
                 [0.0, 0.0, 4.0, 0.0],
                 [0.0, 0.0, 0.0, 0.04]]
stepping:               # swing-foot adjuster (DCM step strategy)
  trigger: capture      # "capture" (DCM leaves the 0-step region) or "saturation" (the paper)
  capture_region: flywheel  # 0-step region of the capture trigger: "flywheel" (foot + hip margin) or "ankle"
  saturation_time: 0.05 # [s]
  kp: 1.0               # landing = kp (zeta - zeta_ref) + kd (zeta_dot - zeta_ref_dot)
  kd: 0.0               # [s]
  swing_time: 0.3       # minimum swing time [s]
  max_step_length: 0.6  # |sagittal step| [m]
  max_step_width: 0.4   # lateral step towards the swing side [m]
  min_step_width: 0.1   # never closer to (or through) the stance leg [m]
  update_period: 0.005  # decision / touchdown tick [s]
  max_steps: 4
  capture_horizon: 0.2   # capture trigger look-ahead before the first step [s]; 0 = the DCM itself
  abort_swing: true      # the look-ahead only lifts the foot: it lands (>= swing_time after lift-off)
                         # once the DCM itself is outside, waits while the look-ahead is, else aborts
  dcm_edge_ankle: true   # while the DCM is past the toe (heel), CoP on the toe (heel): ankle torque at
                         # that limit (stepping diagram only; balance-only results unchanged)
