# FAT-based adaptive multiple-surface sliding control of Huang & Tsai 2008 (WCICA 2008),
# sec. III eqs (3)-(6), (10), (17) -- the law of fat_amssc_huang2008.yaml, unchanged --
# on the pump_cylinder bench of Wang et al. 2022 (Processes 10:1674): servo motor + fixed
# pump, motor_command_V in +-10 V, motor stopped at 0 V inside the dead-zone
# (-0.047 .. +0.028 V). The law reads x and v only.
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("fat_amssc_wang2022").
# Gains: scripts/studies/tune.py tune fat_amssc_wang2022 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# The law names its command motor_command_V here.
# Floats carry a '.' (ROS 2 rejects mixed int/float arrays).
/**/controller:
  ros__parameters:
    preset: fat_amssc_wang2022
    controller: fat-amssc   # the registered controller this file configures (eh-bench list)
    law: huang2008_fat_amssc
    # the pump is a velocity source at every frequency the 1 kHz loop sees (hydraulic
    # natural frequency 8.5e3 rad/s): kv = 136.4 (r/min)/V * 8e-6 m^3/rev / 60 / 0.1134 m^2
    # = 1.604e-4 (m/s)/V (Table 1, eq. 39); design-model G = kv w_h^2 = 1.172e4 m/s^3 per V,
    # c = 2G (G/c = 0.5, the home rule)
    c_gain: 2.3441e+04
    # triple pole p = 60 rad/s of the linearised design model (the home rule)
    k1_per_s: 370.8
    k2_per_s: 0.001439
    k3_per_s: 1.596
    # FAT: 7-term Fourier basis (paper), basis period 1000 s as at home (steps and holds)
    fourier_terms: 7
    basis_frequency_rad_s: 6.283185307179586e-03
    # update laws (10), (17): F_hat's update acts as P = k1/(c q_F) on the velocity source;
    # crossover kv k1/(c q_F) = 20 rad/s (the tuned pid's kp kv) -> q_F; sigma_2 for a
    # 0.1 um offset with |F_hat| ~ c x3 = c 1.77 V 35 s (the holding command, 238 r/min,
    # integrated over the run). Qg, Q3, sigma3 as the paper
    q_f: 1.388e-08
    q_g: 100.0
    q_3: 100.0
    sigma_2: 2.553e-11
    sigma_3: 1.0
    initial_weights_f: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # paper: [1, 0, ..., 0]
    initial_weights_g: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_weights_3: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    adaptation: true
    # motor command = null + gain * u, clipped (+-10 V; 0 V = motor stopped)
    valve_null_voltage_v: 0.0
    output_gain_v: 1.0
    command_min_v: -10.0
    command_max_v: 10.0
    command_name: motor_command_V   # the pump bench's command (the plant refuses another name)
    # the reference of the bench's experiment (wang2022-s-curve), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: s_curve_steps
      initial_m: 0.0
      step_times_s: [5.0, 15.0, 25.0]
      step_deltas_m: [1.0e-04, 5.0e-05, 1.0e-05]
      rise_time_s: 1.0
