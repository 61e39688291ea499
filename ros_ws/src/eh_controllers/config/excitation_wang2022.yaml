# The plant-only frequency-response test (eh_controllers.laws.excitation) on the
# pump_cylinder bench of Wang et al. 2022: u = u0 + kp (xd - x) + kd (xd_dot - v) + r(t),
# a weak position loop holding the piston at the operating point (the scenario's
# reference: x = 0, the paper's 82.06 mm) and an excitation r on the motor command.
# Not a controller to rank (eh_controllers.registry.TEST_INSTRUMENTS): the instrument
# of `eh-bench freqresp` and of the scenario wang2022-plant-freqresp (docs/freqresp.md).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("excitation_wang2022").
/**/controller:
  ros__parameters:
    preset: excitation_wang2022
    controller: excitation   # the registered controller this file configures (eh-bench list)
    law: excitation
    command_name: motor_command_V   # the servo drive's input (eh_plant_sim pump_cylinder)
    command_limits: [-10.0, 10.0]
    # the operating point: the holding command of the data sheet, the speed that feeds
    # Table 1's leakage Ct = 9e-11 m^3/(s Pa) at its load d = 40 kN (238 r/min), through
    # eq. (39)'s dead-zone: br + 238.1/mr = 27.92 mV + 1745.6 mV = 1.7735 V
    operating_command: 1.7735
    # the weak loop: the plant is type 0 (the leakage), x/u = 0.12 mm/V at DC on the data
    # sheet (0.17 mm/V on the rig); kp = 1e4 V/m gives a DC loop gain of 1.2-1.7: it
    # holds the piston within ~60 um of the operating point against the rig's heavier
    # load and larger leakage, and leaves the response above 1 Hz to the plant
    kp_per_m: 1.0e+04
    kd_s_per_m: 0.0
    # the excitation: a logarithmic chirp of 0.5 V from 0.5 to 200 Hz over 20 s, after 3 s of
    # hold; u stays within 1.2-2.9 V, far outside the +-0.05 V dead-zone
    excitation: chirp
    excitation_amplitude: 0.5
    f_start_hz: 0.5
    f_end_hz: 200.0
    duration_s: 20.0
    start_time_s: 3.0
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
