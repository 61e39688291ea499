# FAT-based adaptive multiple-surface sliding control of Huang & Tsai 2008 (WCICA 2008),
# sec. III eqs (3)-(6), (10), (17) -- the law of fat_amssc_huang2008.yaml, unchanged --
# on the valve_cylinder bench of Guan & Pan 2008 (Control Eng. Practice 16:1275): 4/3
# servo valve, +-10 V, null 0 V. The law reads x and v only (no pressures).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("fat_amssc_guan2008").
# Gains: scripts/studies/tune.py tune fat_amssc_guan2008 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# The design rule of the start point: docs/controllers/huang2008_fat_amssc.md.
# Floats carry a '.' (ROS 2 rejects mixed int/float arrays).
/**/controller:
  ros__parameters:
    preset: fat_amssc_guan2008
    controller: fat-amssc   # the registered controller this file configures (eh-bench list)
    law: huang2008_fat_amssc
    # design model x2' = F + G x3: G = beta_e kq (1/V1 + 1/V2) A/m = 3178 m/s^3 per V
    # (Guan & Pan sec. 4 nominal values, kq = g sqrt(Ps/2)); c = 2G (G/c = 0.5, the home rule)
    c_gain: 6357.0
    # tuned (1/s); design-rule start point x0 in brackets: triple pole p = 60 rad/s of the
    # linearised design model (the home rule, same 100 Hz valve): k3 = 3p,
    # k1 + k2 = 8p/(9 G/c), k1 k2 = p^2/(3 G/c). The search drives k2 to ~0 and k3 above
    # the hydraulic resonance (214 rad/s)
    k1_per_s: 632.7
    k2_per_s: 0.4565
    k3_per_s: 572.7
    # FAT: 7-term Fourier basis (paper), basis period 1000 s as at home (not in the paper).
    # The sine's own frequency, pi rad/s, puts its periodic F(t) in the span of the basis and
    # wins after ~20 s, but loses on the 12 s scenario (docs: 1.97 vs 1.02 mm)
    fourier_terms: 7
    basis_frequency_rad_s: 6.283185307179586e-03
    # update laws (10), (17); tuned q_f, sigma_2 in brackets x0: below w_h the valve is a
    # velocity source (kv = 0.0692 (m/s)/V), the law's velocity feedback above k3 is
    # (1/q_F + k1 k2 + k3 (k1 + k2))/c, set to 0.5/kv; sigma_2 for a 20 um offset,
    # sigma_2 |F_hat|/k1 with |F_hat| ~ c x3 ~ c 0.1 m/kv. Qg, Q3, sigma3 as the paper
    q_f: 0.0002284
    q_g: 100.0
    q_3: 100.0
    sigma_2: 1.459e-05
    sigma_3: 1.0
    initial_weights_f: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # paper: [1, 0, ..., 0]
    initial_weights_g: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_weights_3: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    adaptation: true
    # valve input = null + gain * u, clipped (servo valve: +-10 V, closed centre at 0 V)
    valve_null_voltage_v: 0.0
    output_gain_v: 1.0
    command_min_v: -10.0
    command_max_v: 10.0
    command_name: valve_voltage_V   # the bench's command (the plant refuses another name)
    # the reference of the bench's experiment (guan2008-sine), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: sine
      amplitude_m: 0.1
      frequency_hz: 0.5
