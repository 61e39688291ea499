# PID baseline (eh_controllers.laws.pid, the generic law of pid_wang2022.yaml) on the
# valve_cylinder bench of Guan & Pan 2008 (Control Eng. Practice 16:1275): 4/3 servo
# valve, +-10 V, null 0 V. Not a controller of that paper: the bench's model-free
# reference point beside its adaptive sliding law (asmc).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("pid_guan2008").
# Gains: scripts/studies/tune.py tune pid_guan2008 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# Figures: docs/controllers/pid.md.
/**/controller:
  ros__parameters:
    preset: pid_guan2008
    controller: pid   # the registered controller this file configures (eh-bench list)
    law: pid
    command_name: valve_voltage_V   # the servo valve's input (eh_plant_sim valve_cylinder)
    command_limits: [-10.0, 10.0]   # the valve's +-10 V
    # tuned (V/m, V/(m s), V s/m, s); design-rule start point x0 in brackets:
    # valve as a velocity source below the hydraulic resonance, kv = g sqrt(Ps/2)/A =
    # 0.0692 (m/s)/V, w_h = 214 rad/s; crossover w_h/5: kp = 43/kv, PI zero at 43/4 rad/s,
    # D zero at w_h, Tf = 2 ms
    kp_per_m: 345.8
    ki_per_m_s: 3.908e+04
    kd_s_per_m: 24.95
    derivative_filter_s: 0.833
    # fixed (not tuned): as pid_wang2022; no bias (the valve's null is 0 V)
    derivative_on: error
    antiwindup_tracking_s: 0.05
    output_offset: 0.0
    # the reference of the bench's experiment (guan2008-sine), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: sine
      amplitude_m: 0.1
      frequency_hz: 0.5
