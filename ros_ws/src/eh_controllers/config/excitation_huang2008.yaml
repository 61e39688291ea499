# The plant-only frequency-response test (eh_controllers.laws.excitation) on the
# pneumatic_cylinder bench of Huang & Tsai 2008: u = u0 + kp (xd - x) + kd (xd_dot - v) + r(t),
# a weak position loop holding the piston at the operating point (the scenario's
# reference: x = 0.5 m, mid-stroke) and an excitation r on the valve command.
# Not a controller to rank (eh_controllers.registry.TEST_INSTRUMENTS): the instrument
# of `eh-bench freqresp` and of the scenario huang2008-plant-freqresp (docs/freqresp.md).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("excitation_huang2008").
/**/controller:
  ros__parameters:
    preset: excitation_huang2008
    controller: excitation   # the registered controller this file configures (eh-bench list)
    law: excitation
    command_name: valve_voltage_V   # the proportional valve's input (eh_plant_sim pneumatic_cylinder)
    command_limits: [0.0, 10.0]     # MPYE input range
    # the operating point: the valve's catalogue null (Festo: mid-position at 5 V)
    operating_command: 5.0
    # the weak loop: x/u = G/(s (s^2 + w_pn^2)) with G = 150 m/s^3 per V and
    # w_pn^2 = 250 s^-2 at the hold (pid_huang2008.yaml's design numbers). A P loop alone
    # destabilises the nearly undamped air spring (Routh: 2 zeta w_pn (w_pn^2 + G kd) > G kp),
    # so it gets velocity feedback: kd = 0.5 V s/m, kp = 2 V/m (G kp = 300 s^-3, within
    # the bound for zeta >= 0.05)
    kp_per_m: 2.0
    kd_s_per_m: 0.5
    # the excitation: a logarithmic chirp of 0.5 V (5 % of the valve's range) from 0.5 to
    # 20 Hz over 30 s, after 2 s of hold
    excitation: chirp
    excitation_amplitude: 0.5
    f_start_hz: 0.5
    f_end_hz: 20.0
    duration_s: 30.0
    start_time_s: 2.0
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
      value_m: 0.5
