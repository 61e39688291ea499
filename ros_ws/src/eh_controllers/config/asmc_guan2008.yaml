# Adaptive sliding mode control of Guan & Pan 2008 (Control Eng. Practice 16:1275),
# sec. 3.3 eqs (24)-(30), tuned for the bench (valve_cylinder at 1 kHz).
# ROS 2 parameter file for the controller node (--ros-args --params-file ...), also
# read by the in-process path via eh_controllers.presets.PRESETS.load("asmc_guan2008").
# Used by the registry names "asmc" (as is), "asmc-noadapt" (adaptation: false) and
# "asmc-paper" (the paper's lambda and rates, no valve compensation).
# Gains: scripts/studies/tune.py tune asmc_guan2008 (docs/tuning.md: the one procedure and budget
# of every tuning, on rigs drawn apart from the ones eh-bench reproduce scores), rounded
# to four digits.
# Every other number and its origin: docs/controllers/guan2008_asmc.md.
# Floats carry a '.' (ROS 2 rejects mixed int/float arrays). 'adaptation' is left out
# on purpose: it defaults to true, and asmc-noadapt sets it false.
/**/controller:
  ros__parameters:
    preset: asmc_guan2008
    controller: asmc   # the registered controller this file configures (eh-bench list)
    law: asmc
    # nominal design model = initial estimates (paper sec. 4)
    piston_area_m2: 8.765043503515525e-04   # pi/4 (0.040^2 - 0.022^2)
    mass_kg: 100.0
    spring_rate_n_m: 7000.0
    bulk_modulus_pa: 7.0e+08
    leakage_m3_s_pa: 1.0e-15
    flow_gain_1_m3_s_v_sqrtpa: 3.5e-08
    flow_gain_2_m3_s_v_sqrtpa: 3.5e-08
    volume_1_m3: 2.2e-04
    volume_2_m3: 2.5e-04
    # uncertainty of each physical parameter -> projection bounds of theta1..9, phi1..2
    mass_range_kg: [80.0, 120.0]                          # +-20 %
    spring_rate_range_n_m: [5600.0, 8400.0]               # +-20 %
    bulk_modulus_range_pa: [4.9e+08, 9.1e+08]             # +-30 % (air, temperature)
    leakage_range_m3_s_pa: [1.0e-16, 1.0e-14]             # /10 .. x10
    flow_gain_1_range_m3_s_v_sqrtpa: [2.8e-08, 4.2e-08]   # +-20 %
    flow_gain_2_range_m3_s_v_sqrtpa: [2.8e-08, 4.2e-08]   # +-20 %
    # V_i ranges are A*[L_i, B_i] = [1.75e-4, 4.82e-4] m^3: covers the long-pipe rig
    # (3.64e-4) with 30 % margin; the paper's B = 0.7 lets phi1 wander to 0.49 (7x nominal)
    # and destabilises the adaptive loop (docs)
    l1_m: 0.2
    l2_m: 0.2
    b1_m: 0.55
    b2_m: 0.55
    # sliding surface and robust term (paper: lambda = 6, h = 20; retuned, see docs)
    lambda_per_s: 26.88
    h_gain: 0.5375
    d1: 0.05
    d2: 0.01
    delta: 0.01
    # adaptation rates in the SI units of the derived theta (see docs):
    # retuned (tune.py); the paper's Gamma2 is rescaled by 1/(2.43e4)^2 to the SI theta (docs)
    gamma_theta_a: [58.65, 1466.0, 0.01466, 1466.0, 1466.0]
    gamma_theta_b: [8.788e-08, 8.788e-09, 1.318e-12, 1.318e-12]
    gamma_phi: [47.38, 47.38]
    adapt_when_saturated: false
    # discrete-time implementation (see docs: what 1 kHz needs)
    integral_rule: trapezoid
    direction_switch: numerator
    prediction: half_step
    jerk_estimate: difference
    valve_lag_s: 0.0
    valve_inverse_hz: 100.0        # nominal spool bandwidth (-90 deg) of the HRV valve
    valve_inverse_damping: 0.7
    # the rig's DAQ filters every reading (250 Hz first order, the paper's "low-pass filter";
    # docs/plants/valve_cylinder.md): its lag, 1/(2 pi 250 Hz), is a data-sheet figure of the DAQ
    measurement_lag_s: 0.0006366197723675814
    denominator_floor: 0.02
    command_limit_v: 10.0
    # the reference of the paper's experiment (guan2008-sine), so that ros2 run / launch
    # track something out of the box; eh-bench run passes its scenario's instead
    reference:
      type: sine
      amplitude_m: 0.1
      frequency_hz: 0.5
