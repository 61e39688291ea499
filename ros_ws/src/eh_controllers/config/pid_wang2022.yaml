# PID baseline of Wang et al. 2022 (Processes 10:1674), sec. 5.2, for the pump_cylinder
# bench. The law is generic (eh_controllers.laws.pid: reads x_m only; command name and
# limits come from here), so other benches only need another preset.
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("pid_wang2022").
# The paper gives no gains.
# Gains: scripts/studies/tune.py tune pid_wang2022 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# Figures: docs/controllers/pid.md.
/**/controller:
  ros__parameters:
    preset: pid_wang2022
    controller: pid   # the registered controller this file configures (eh-bench list)
    law: pid
    command_name: motor_command_V
    command_limits: [-10.0, 10.0]
    # tuned (V/m, V/(m s), V s/m, s)
    kp_per_m: 1.102e+05
    ki_per_m_s: 9.158e+04
    kd_s_per_m: 0.4341
    derivative_filter_s: 0.2308
    # fixed (not tuned)
    derivative_on: error
    antiwindup_tracking_s: 0.05
    output_offset: 0.0
    # the reference of the paper's experiment (wang2022-s-curve), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: s_curve_steps
      initial_m: 0.0
      step_times_s: [5.0, 15.0, 25.0]
      step_deltas_m: [1.0e-04, 5.0e-05, 1.0e-05]
      rise_time_s: 1.0
