# Guan & Pan 2008 (Control Eng. Practice 16:1275), valve-controlled double-rod
# cylinder, experiment (a): nominal pipelines (0.8 m valve-cylinder lines).
# ROS 2 parameter file for the plant node (--ros-args --params-file ...), also read
# by the in-process simulation via eh_plant_sim.presets.PRESETS.load().
# Pressures are gauge. Every number and its origin: docs/plants/valve_cylinder.md.
# Floats are written with a '.' and a signed exponent so that both YAML 1.1 (PyYAML)
# and the ROS 2 parser read them as doubles.
/**/plant:
  ros__parameters:
    preset: guan2008_nominal
    bench: valve_cylinder   # the plant model this file configures (eh_plant_sim.registry)
    # cylinder and load, eq. (1) -- paper sec. 4
    piston_area_m2: 8.765043503515525e-04   # pi/4 (0.040^2 - 0.022^2), cylinder 40/22/300 mm
    stroke_m: 0.3                           # paper sec. 4
    mass_kg: 106.0                          # rig: the paper's 100 kg + piston, rod and fixtures (the law keeps 100)
    spring_stiffness_n_m: 7000.0            # paper sec. 4
    external_force_n: 0.0                   # constant load force (not given; zero)
    # seal friction (part of Fl), LuGre model; assumptions, see the docs
    coulomb_friction_n: 40.0                # ~0.8 % of A*Ps (seals of a 40 mm cylinder)
    static_friction_n: 60.0                 # breakaway 1.5 x Coulomb, typical of elastomer piston seals
    stribeck_velocity_m_s: 5.0e-03          # friction falls from breakaway to Coulomb within ~5 mm/s
    bristle_stiffness_n_m: 2.0e+06          # pre-sliding 20 um at F_c (hydraulic seals: 10-50 um)
    bristle_damping_n_s_m: 1.4e+04          # bristle damping ratio ~0.5 with m = 100 kg
    viscous_friction_n_s_m: 300.0           # ~90 N at the 0.31 m/s peak of the test
    # hydraulics, eqs (2)-(5) -- paper sec. 4
    bulk_modulus_pa: 5.6e+08                # rig: -20 % of the paper's 700 MPa: air and oil at 45 degC (docs)
    leakage_coefficient_m3_s_pa: 3.0e-15    # rig: x3 the paper's Ct, worn piston seal (docs)
    valve_gain_1_m3_s_v_sqrtpa: 3.3e-08     # rig: -6 % (metering edge A, discharge coefficient)
    valve_gain_2_m3_s_v_sqrtpa: 3.6e-08     # rig: +3 % (metering edge B)
    volume_1_m3: 2.2e-04                    # at mid-stroke, incl. valve and 0.8 m pipe
    volume_2_m3: 2.5e-04
    supply_pressure_pa: 6.0e+06             # 60 bar, relief valve
    return_pressure_pa: 0.0
    cavitation_pressure_pa: 0.0             # make-up check valves from return (modelling choice)
    orifice_laminar_pressure_pa: 5.0e+04    # regularisation of sqrt near zero drop (0.5 bar)
    # servo valve: Bosch HRV (4WRPEH-class), not in the paper's model
    valve_bandwidth_hz: 85.0                # rig: the HRV at +-40 % signal and 60 bar (data sheet: 100 Hz)
    valve_damping_ratio: 0.85               # rig: large-signal damping (data sheet class: 0.7)
    valve_spool_limit_v: 10.0               # opening saturates at the +-10 V travel
    # instruments and DAQ, paper sec. 4: x, v, a, P1, P2, Ps, Pr transducers, each through
    # a low-pass filter into a 12-bit A/D; corner, spans and noise are assumptions (docs)
    adc_bits: 12                            # paper: "12-bit A/D and D/A board"
    signal_lowpass_hz: 250.0                # paper names no corner: ~7x the 34 Hz w_h, Nyquist/2
    position_range_m: 0.15                  # +-0.15 m, the stroke: LSB 73.2 um
    velocity_range_m_s: 0.5                 # +-0.5 m/s (test peak 0.314 m/s): LSB 0.244 mm/s
    acceleration_range_m_s2: 20.0           # +-20 m/s^2: LSB 9.77 mm/s^2
    pressure_full_scale_pa: 1.0e+07         # 0..100 bar transducers: LSB 2441 Pa
    position_noise_std_m: 1.0e-05           # transducer + cabling
    velocity_noise_std_m_s: 5.0e-04
    acceleration_noise_std_m_s2: 0.05
    pressure_noise_std_pa: 2000.0
    seed: 0
    # initial state: mid-stroke at rest, P1 = P2 = (Ps + Pr)/2
    initial_position_m: 0.0
    initial_pressures_equilibrium: true
    initial_pressure_1_pa: 3.0e+06          # used only if initial_pressures_equilibrium is false
    initial_pressure_2_pa: 3.0e+06
    # numerics
    integrator_max_substep_s: 5.0e-04
