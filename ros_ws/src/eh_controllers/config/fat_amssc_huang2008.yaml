# FAT-based adaptive multiple-surface sliding control of Huang & Tsai 2008 (WCICA 2008),
# sec. III eqs (3)-(6), (10), (17), retuned for the bench (pneumatic_cylinder at 1 kHz).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("fat_amssc_huang2008").
# Used by the registry names "fat-amssc" (as is) and "fat-amssc-paper" (the paper's
# K = [1000, 100, 2], c = 1, Q = 100 I7, sigma = [1, 1] over this file).
# Gains: scripts/studies/tune.py tune fat_amssc_huang2008 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# Every other number and its origin: docs/controllers/huang2008_fat_amssc.md.
# Floats carry a '.' (ROS 2 rejects mixed int/float arrays).
/**/controller:
  ros__parameters:
    preset: fat_amssc_huang2008
    controller: fat-amssc   # the registered controller this file configures (eh-bench list)
    law: huang2008_fat_amssc
    # sliding surfaces, tuned (above) from the design rule's triple closed-loop pole
    # p = 60 rad/s of the linearised design model x2' = G x3 with G/c = 0.5 (G ~ 150 m/s^3
    # per V at the hold, c = 300): k3 = 3p, k1 + k2 = 8p/(9 G/c), k1 k2 = p^2/(3 G/c),
    # i.e. 74.415, 32.251, 180 (paper: 1000, 100, 2, c = 1)
    k1_per_s: 55.81
    k2_per_s: 7.663
    k3_per_s: 105.8
    c_gain: 300.0
    # FAT: 7-term Fourier basis (paper), basis period 1000 s (not in the paper)
    fourier_terms: 7
    basis_frequency_rad_s: 6.283185307179586e-03
    # update laws (10), (17), q_f and sigma_2 tuned from 2.0e-3 and 1.0e-5: QF fast enough to carry the mismatch of x2' = F + G x3
    # (F_hat ~ -c x3 after the move), sigma2 small enough for a < 0.1 mm hold offset;
    # Qg, Q3, sigma3 as the paper (paper: Q = 100 I7, sigma = [1, 1])
    q_f: 0.001383
    q_g: 100.0
    q_3: 100.0
    sigma_2: 4.611e-06
    sigma_3: 1.0
    initial_weights_f: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # paper: [1, 0, ..., 0]
    initial_weights_g: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_weights_3: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    adaptation: true
    # valve input = null + gain * u, clipped (MPYE: 0..10 V, mid-position 5 V)
    valve_null_voltage_v: 5.0
    output_gain_v: 1.0
    command_min_v: 0.0
    command_max_v: 10.0
    command_name: valve_voltage_V   # the bench's command (the plant refuses another name)
    # the reference of the paper's experiment (huang2008-step), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: fifth_order_move
      start_m: 0.0
      end_m: 0.5
      start_time_s: 0.0
      duration_s: 1.0
