# PID baseline (eh_controllers.laws.pid, the generic law of pid_wang2022.yaml) on the
# pneumatic_cylinder bench of Huang & Tsai 2008 (WCICA 2008): Festo MPYE 5/3 proportional
# valve, 0..10 V, mid-position (null) 5 V. Not a controller of that paper: the bench's
# model-free reference point beside its FAT-based adaptive law (fat-amssc).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("pid_huang2008").
# Gains: scripts/studies/tune.py tune pid_huang2008 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# Figures: docs/controllers/pid.md.
/**/controller:
  ros__parameters:
    preset: pid_huang2008
    controller: pid   # the registered controller this file configures (eh-bench list)
    law: pid
    command_name: valve_voltage_V   # the proportional valve's input (eh_plant_sim pneumatic_cylinder)
    command_limits: [0.0, 10.0]     # MPYE input range
    # tuned (V/m, V/(m s), V s/m, s); design-rule start point x0 in brackets:
    # x/u = G/(s (s^2 + w_pn^2)), G = 150 m/s^3 per V at the hold, w_pn^2 = 250 s^-2
    # (fat_amssc_huang2008.yaml's design numbers): kd for damping ratio 0.7 of
    # s^2 + G kd s + w_pn^2, kp a quarter of the PD Routh bound kd w_pn^2, integral time
    # kp/ki = 10 s, Tf = 2 ms. The search ends at a PD: the integral hunts against the
    # static friction (docs/controllers/pid.md)
    kp_per_m: 178.2
    ki_per_m_s: 0.01387
    kd_s_per_m: 15.27
    derivative_filter_s: 0.0004901
    # fixed (not tuned)
    derivative_on: error
    antiwindup_tracking_s: 0.05
    output_offset: 5.0   # the valve's null (Festo: mid-position at 5 V); u = 5 V + PID
    # the reference of the bench's experiment (huang2008-step), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: fifth_order_move
      start_m: 0.0
      end_m: 0.5
      start_time_s: 0.0
      duration_s: 1.0
