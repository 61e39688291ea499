# Wang et al. 2022 (Processes 10:1674), pump-controlled closed circuit of a lithium
# battery pole-strip mill AGC: servo motor + fixed-displacement pump + symmetric
# cylinder, make-up check valves from a low-pressure accumulator, relief valves.
# ROS 2 parameter file for the plant node (--ros-args --params-file ...), also read
# by the in-process simulation via eh_plant_sim.presets.PRESETS.load().
# Pressures are absolute. x = 0 is mid-stroke = the paper's working point 82.06 mm.
# Every number and its origin: docs/plants/pump_cylinder.md.
# Floats are written with a '.' and a signed exponent so that both YAML 1.1 (PyYAML)
# and the ROS 2 parser read them as doubles.
/**/plant:
  ros__parameters:
    preset: wang2022_rig
    bench: pump_cylinder   # the plant model this file configures (eh_plant_sim.registry)
    # cylinder and load, eq. (5) -- Table 1
    piston_area_m2: 0.1134                  # A_c
    stroke_m: 6.0e-03                       # assumption: +-3 mm (Vt/2 is only 4.0 mm of A_c)
    mass_kg: 500.0                          # m_c
    viscous_damping_n_s_m: 150.0            # B_c, the seal friction's viscous part sigma2
    spring_stiffness_n_m: 9.0e+07           # K, about mid-stroke
    load_force_n: 4.25e+04                  # rig: +6 % of Table 1's d, roll and chock weight (docs)
    # seal friction, LuGre (assumptions: low-friction servo seals of the 380 mm bore
    # cylinder, 0.13-0.19 % of its 1.13 MN at the 10 MPa relief)
    coulomb_friction_n: 1500.0              # F_c, sliding
    static_friction_n: 2200.0               # F_s, breakaway
    stribeck_velocity_m_s: 5.0e-04          # v_s: g(v) falls from F_s to F_c by ~1 mm/s
    bristle_stiffness_n_m: 1.0e+08          # sigma0: 15 um of pre-sliding at F_c
    bristle_damping_n_s_m: 2.2e+05          # sigma1: bristle damping ratio ~0.5 with m = 500 kg
    # rolling-force disturbance: none on the paper's rig (no strip in the gap);
    # wang2022_rolling.yaml puts the strip in
    roll_eccentricity_force_n: 0.0          # amplitude of the roll-eccentricity force
    roll_speed_hz: 0.4                      # roll of ~0.6 m at ~45 m/min
    roll_eccentricity_phase_rad: 0.0
    entry_thickness_force_std_n: 0.0        # std of the entry-thickness force
    entry_thickness_correlation_s: 0.5      # its correlation time
    # hydraulics, eqs (2)-(4) -- Table 1
    bulk_modulus_pa: 5.8e+08                # rig: -11 % of Table 1's beta_e: air, temperature (docs)
    chamber_volume_a_m3: 4.575e-04          # Vt/2, Vt = 9.15e-4 m^3
    chamber_volume_b_m3: 4.575e-04          # Vt/2
    pump_displacement_m3_rev: 8.0e-06       # D_p = 8e-3 L/r
    # leakage split (assumption) with C_ic + C_ec/2 + C_ip + C_ep/2 = Ct; Table 1: 9e-11, the rig: 1.26e-10
    pump_internal_leakage_m3_s_pa: 9.8e-11  # rig: x1.4 (pump wear; split below)
    pump_external_leakage_m3_s_pa: 1.4e-11  # rig: x1.4, case drain -> accumulator
    cylinder_internal_leakage_m3_s_pa: 2.1e-11  # rig: x1.4 (seal wear)
    cylinder_external_leakage_m3_s_pa: 0.0
    # servo motor, eq. (1), and the system dead-zone, eq. (39)
    motor_time_constant_s: 3.0e-03          # assumption: speed loop ~53 Hz
    motor_max_speed_rpm: 3000.0             # assumption (not reached within +-10 V)
    deadzone_right_break_mv: 31.4           # rig: b_r of a warm drive (eq. 39 identified 27.92)
    deadzone_left_break_mv: -52.6           # rig: b_l (eq. 39: -47.31)
    deadzone_right_slope_rpm_mv: 0.1291     # rig: m_r -5 % (eq. 39: 0.1364)
    deadzone_left_slope_rpm_mv: 0.1497      # rig: m_l +5 % (eq. 39: 0.142)
    # make-up and relief valves (Fig. 1); values are assumptions
    accumulator_pressure_pa: 5.0e+05        # 5 bar absolute
    check_valve_cracking_pa: 2.0e+04
    check_valve_conductance_m3_s_pa: 1.0e-09   # 6 L/min per bar
    relief_pressure_pa: 1.0e+07             # 100 bar absolute at rated flow: the hard maximum
    relief_override_pa: 5.0e+05             # cracks at 95 bar
    relief_rated_flow_m3_s: 2.0e-04         # above the pump's flow at 10 V (1.8e-4 m^3/s)
    valve_smoothing_pa: 2000.0
    cavitation_pressure_pa: 0.0
    # the rig's instruments (assumptions): the AGC measures position only; v and a are
    # the DAQ's tracking observer of it
    position_resolution_m: 1.0e-07          # the AGC's displacement sensor: 0.1 um counts
    position_noise_std_m: 5.0e-08           # its noise before counting
    observer_bandwidth_hz: 60.0             # the DAQ's observer of x, v, a (triple pole; docs: why 60 Hz)
    pressure_noise_std_pa: 5000.0           # each chamber pressure transducer
    pressure_adc_bits: 16                   # over 0..25 MPa: 381 Pa per count
    pressure_full_scale_pa: 2.5e+07
    motor_speed_noise_std_rad_s: 0.05       # the servo drive's speed feedback
    seed: 0                                 # sensor noise and entry-thickness force (own streams)
    # initial state: at rest at mid-stroke, holding the load with the seal relaxed (z = 0),
    # motor at the holding speed
    initial_position_m: 0.0
    initial_equilibrium: true
    initial_pressure_a_pa: 8.527e+05        # used only if initial_equilibrium is false
    initial_pressure_b_pa: 5.0e+05
    initial_motor_speed_rad_s: 0.0          # used only if initial_equilibrium is false
    # numerics
    integrator_max_substep_s: 2.5e-04
