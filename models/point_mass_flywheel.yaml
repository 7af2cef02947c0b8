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
# No LQR weights: Q, R and Q_short_side are derived from the robot itself
# (docs/untuned_robots.md; `drake-lippfm design --params point_mass_flywheel` prints them).
# They recover as much as or more than the hand-tuned weights this file used to
# carry (docs/capture.md), with and without a step.
controller:
  design: four_state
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
