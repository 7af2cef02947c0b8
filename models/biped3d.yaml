# The 3D URDF biped (models/biped3d.urdf) as one LIPPFM per plane (Kasaei et
# al. 2018, Eq. 1), SI units. Values computed from the URDF through
# MultibodyPlant in the single-support standing state (crouch 0.2 rad, COM
# over the left ankle; drake_lippfm/multibody/biped3d_mapping.py says how) and
# rounded to 4 digits; tests/test_biped3d.py checks them within 1 %.
name: biped3d
model_url: package://drake_lippfm/biped3d.urdf
sagittal: &sagittal
  name: biped3d (sagittal)
  m: 21.6      # legs + feet [kg]
  h: 0.4830    # ankle -> legs' COM [m]
  Ip: 7.075    # legs about the stance ankle's pitch axis, stance foot excluded [kg m^2]
  M: 50.0      # torso [kg]
  H: 0.8743    # ankle -> torso COM [m]
  Iw: 8.0      # torso about its COM, pitch [kg m^2]
  g: 9.81
  foot:        # ankle -> sole edges [m] (the URDF's corner spheres)
    toe: 0.20
    heel: 0.10
    inner: 0.05
    outer: 0.08
  hip:
    torque_limit: 100.0   # |tau_w| the whole-body controller asks of the torso [N m]
    angle_limit: 0.5      # [rad]
  fall_angle: 0.5
  controller:             # as models/default.yaml
    design: four_state
    Q: [[2500.0, 0.0, 0.0, 0.0],
        [0.0, 100.0, 0.0, 0.0],
        [0.0, 0.0, 4.0, 0.0],
        [0.0, 0.0, 0.0, 0.04]]
    R: [[2.7777777777777778e-4, 0.0],
        [0.0, 4.4444444444444447e-5]]
  stepping:
    trigger: capture
    capture_region: flywheel
    kp: 1.0
    kd: 0.0
    swing_time: 0.3
    max_step_length: 0.4
    max_step_width: 0.4
    min_step_width: 0.15
    update_period: 0.01
    max_steps: 2
    capture_horizon: 0.0
    abort_swing: false
    dcm_edge_ankle: false
lateral:
  <<: *sagittal
  name: biped3d (lateral)
  Ip: 7.269    # legs about the stance ankle's roll axis, stance foot excluded [kg m^2]
  Iw: 6.0      # torso about its COM, roll [kg m^2]
