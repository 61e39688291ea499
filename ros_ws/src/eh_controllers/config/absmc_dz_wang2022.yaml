# Adaptive backstepping sliding mode control + smooth dead-zone inverse of Wang et al.
# 2022 (Processes 10:1674), sec. 4, eqs (11)-(46), tuned for the bench (pump_cylinder at 1 kHz).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("absmc_dz_wang2022").
# The paper gives no gains.
# Gains: scripts/studies/tune.py tune absmc_dz_wang2022 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# Figures: docs/controllers/wang2022_absmc_dz.md.
# Units: SI, the ABSMC output u_d (pump speed) in r/min, the command in volts.
/**/controller:
  ros__parameters:
    preset: absmc_dz_wang2022
    controller: absmc-dz   # the registered controller this file configures (eh-bench list)
    law: wang2022_absmc_dz
    # nominal design model = initial estimates (Table 1)
    piston_area_m2: 0.1134
    mass_kg: 500.0
    viscous_damping_n_s_m: 150.0
    spring_stiffness_n_m: 9.0e+07
    total_leakage_m3_s_pa: 9.0e-11
    bulk_modulus_pa: 6.5e+08
    total_volume_m3: 9.15e-04
    pump_displacement_m3_rev: 8.0e-06
    load_force_n: 4.0e+04
    # uncertainty ranges -> projection boxes of tau1..tau5 (corner evaluation)
    mass_range_kg: [400.0, 600.0]                       # +-20 %
    viscous_damping_range_n_s_m: [0.0, 1000.0]
    spring_stiffness_range_n_m: [6.0e+07, 1.2e+08]      # -33/+33 %
    total_leakage_range_m3_s_pa: [4.5e-11, 1.8e-10]     # /2 .. x2
    bulk_modulus_range_pa: [4.5e+08, 8.5e+08]           # -30/+30 % (air, temperature)
    total_volume_range_m3: [7.5e-04, 1.1e-03]
    pump_displacement_range_m3_rev: [5.6e-06, 1.04e-05] # +-30 %: also absorbs an error of the dead-zone slopes
    load_force_range_n: [0.0, 8.0e+04]
    # backstepping (16), (24) and sliding surface (26), reaching gain (33): tuned
    k1_per_s: 10.9
    k2_per_s: 20.47
    c1_per_s2: 24.14
    c2_per_s: 0.0217
    k3_rpm_s2_per_m: 0.3037
    # adaptation (35): d tau_i/dt = s * regressor_i / gamma_i: tuned
    gamma: [2.131e-13, 1.351e-08, 0.001125, 6.816e-06, 4.989e-05]
    adapt_when_saturated: false
    # smooth dead-zone inverse (40)-(46): the paper's measured dead-zone (39), e0 chosen
    dead_zone_inverse: true
    dz_right_break_mv: 27.92
    dz_left_break_mv: -47.31
    dz_right_slope_rpm_mv: 0.1364
    dz_left_slope_rpm_mv: 0.142
    e0_rpm: 5.0
    command_limit_v: 10.0
    # the reference of the paper's experiment (wang2022-s-curve), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: s_curve_steps
      initial_m: 0.0
      step_times_s: [5.0, 15.0, 25.0]
      step_deltas_m: [1.0e-04, 5.0e-05, 1.0e-05]
      rise_time_s: 1.0
