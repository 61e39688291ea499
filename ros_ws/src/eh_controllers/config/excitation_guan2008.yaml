# The plant-only frequency-response test (eh_controllers.laws.excitation) on the
# valve_cylinder bench of Guan & Pan 2008: u = u0 + kp (xd - x) + kd (xd_dot - v) + r(t),
# a weak position loop holding the piston at the operating point (xd, the scenario's
# reference: x = 0, mid-stroke) and an excitation r on the valve command.
# Not a controller to rank (eh_controllers.registry.TEST_INSTRUMENTS): the instrument
# of `eh-bench freqresp` and of the scenario guan2008-plant-freqresp (docs/freqresp.md).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("excitation_guan2008").
/**/controller:
  ros__parameters:
    preset: excitation_guan2008
    controller: excitation   # the registered controller this file configures (eh-bench list)
    law: excitation
    command_name: valve_voltage_V   # the servo valve's input (eh_plant_sim valve_cylinder)
    command_limits: [-10.0, 10.0]
    # the operating point: the valve's null (data sheet: 0 V, critical centre)
    operating_command: 0.0
    # the weak loop: the valve as a velocity source kv = g sqrt(Ps/2)/A = 0.069 (m/s)/V
    # (data sheet), so kp = 20 V/m puts the loop's crossover at kp kv = 1.4 rad/s
    # (0.22 Hz), a fifth of the lowest excited frequency and 1/130 of the hydraulic
    # resonance (w_h = 214 rad/s, data sheet); no velocity feedback
    kp_per_m: 20.0
    kd_s_per_m: 0.0
    # the excitation: a logarithmic chirp of 0.2 V (2 % of the valve's range: the small-signal
    # response, where the orifice flows stay near their linearisation) from 1 to 200 Hz
    # over 20 s, after 1 s of hold
    excitation: chirp
    excitation_amplitude: 0.2
    f_start_hz: 1.0
    f_end_hz: 200.0
    duration_s: 20.0
    start_time_s: 1.0
    taper_s: 0.5
    sweep: log
    period_s: 0.0
    lines: 0
    phase_rule: schroeder
    seed: 0
    steps: 10
    spacing: log
    # the operating point the loop holds, so that ros2 run / launch do something out of
    # the box; eh-bench run passes its scenario's reference instead
    reference:
      type: constant
      value_m: 0.0
