# The workstation geometry every service shares. Base frame L_0: robot base origin, +y towards
# the container, +z up; metres.
workstation:
  arm_id: panda
  camera_id: d435
  table_z_m: 0.0                     # table top z_TT
  pot_center_m: [0.0, 0.55]          # container axis when the UGV has delivered it
  reach_m: [-0.35, 0.35, 0.85]       # Eq. 1: x_min, x_max, y_max
  # Hand-eye calibration T_f^c (row-major): the camera 5 cm beside the flange axis, 4 cm along
  # it, its optical axis along the flange z.
  hand_eye_T_flange_camera: [0, -1, 0, 0.05,
                             1, 0, 0, 0.0,
                             0, 0, 1, 0.04,
                             0, 0, 0, 1]
  observe_camera_position_m: [0.0, 0.22, 0.62]  # observation pose: camera origin
  observe_look_at_m: [0.0, 0.55, 0.12]          # and the point it looks at
