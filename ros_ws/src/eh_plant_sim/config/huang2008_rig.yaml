# Huang & Tsai 2008 (WCICA 2008), pressure-sensor-free pneumatic servo, sec. IV:
# Festo MPYE-5-1/8-HF-010-B proportional valve + DNC-40-1000-PPV-A cylinder, supply
# regulated at 6 bar, Mitutoyo AT115-1000 encoder (5 um) read by a PCL-711B card in a
# 1 ms ISR, water-tank payload 12 -> 18 kg at 0.5 kg/s, homing P1 = Patm, P2 = PS, x = 0.
# ROS 2 parameter file for the plant node (--ros-args --params-file ...), also read
# by the in-process simulation via eh_plant_sim.presets.PRESETS.load().
# Pressures named *_gauge_pa are gauge; all others (and the p1_pa, p2_pa signals) are
# absolute. Every number and its origin: docs/plants/pneumatic_cylinder.md.
# Floats are written with a '.' and a signed exponent so that both YAML 1.1 (PyYAML)
# and the ROS 2 parser read them as doubles.
/**/plant:
  ros__parameters:
    preset: huang2008_rig
    bench: pneumatic_cylinder   # the plant model this file configures (eh_plant_sim.registry)
    # cylinder DNC-40-1000 -- paper sec. IV
    piston_area_1_m2: 1.2566e-03            # paper (pi/4 0.040^2, 40 mm bore)
    piston_area_2_m2: 1.0556e-03            # paper (pi/4 (0.040^2 - 0.016^2), 16 mm rod)
    stroke_m: 1.0                           # paper: 1 m
    dead_volume_1_m3: 2.0420166941154068e-05  # assumption: A1 * 5 mm + 0.5 m of 6 mm bore tube
    dead_volume_2_m3: 1.941516694115407e-05   # assumption: A2 * 5 mm + 0.5 m of 6 mm bore tube
    inclination_rad: 0.0                    # horizontal: the paper's f2 = d/M has no gravity
    # payload: the filling water tank -- paper sec. IV
    piston_rod_mass_kg: 1.808336149163512   # assumption: piston 0.23 kg + 1 m of 16 mm steel rod
    payload_initial_kg: 12.4                # rig: the paper's 12 kg + the tank's fittings (docs)
    payload_final_kg: 18.4                  # rig: the paper's 18 kg + the same fittings
    payload_fill_rate_kg_s: 0.5             # paper
    payload_fill_start_s: 0.0               # not stated; filling during the whole experiment from t = 0
    # seal friction, LuGre (the paper's d(t), not quantified)
    coulomb_friction_n: 30.0                # assumption: 4 % of the 754 N theoretical force at 6 bar
    static_friction_n: 40.0                 # assumption: breakaway 1.33 x Coulomb
    stribeck_velocity_m_s: 0.02             # assumption
    bristle_stiffness_n_m: 1.5e+06          # assumption: pre-sliding travel F_c/sigma0 = 20 um (elastomer lip seal)
    bristle_damping_n_s_m: 4.6e+03          # bristle damping ratio sigma1/(2 sqrt(sigma0 M)) = 0.5 at M = 14 kg (0.42 at 20 kg)
    viscous_friction_n_s_m: 60.0            # assumption (57 N at the move's 0.94 m/s peak)
    # air and boundary pressures
    supply_pressure_gauge_pa: 6.0e+05       # paper's PS = 6e5 Pa, read as the regulator's gauge setting
    atmospheric_pressure_pa: 101325.0       # standard atmosphere
    supply_temperature_k: 293.15            # 20 degC (ANR reference temperature)
    heat_capacity_ratio: 1.4                # air (the paper's k)
    gas_constant_j_kg_k: 287.05             # dry air (the paper's R)
    polytropic_index: 1.4                   # adiabatic, n = k (the paper's chamber law)
    # valve MPYE-5-1/8-HF-010-B
    valve_nominal_flow_l_min: 650.0         # rig: -7 % of Festo's 700 l/min qnN (catalogue tolerance)
    critical_pressure_ratio: 0.528          # (2/(k+1))^(k/(k-1)), the paper's choked limit
    laminar_pressure_ratio: 0.995           # regularisation of the flow near zero drop
    valve_null_voltage_v: 5.06              # rig: the valve's own null (Festo: mid-position at 5 V +- 0.1 V)
    valve_underlap: 0.005                   # assumption: centre leakage ~9 l/min ANR at 6 bar
    valve_bandwidth_hz: 100.0               # assumption: order of the MPYE's critical frequency
    valve_damping_ratio: 0.7                # assumption
    # instruments and DAQ -- paper sec. IV
    position_resolution_m: 5.0e-06          # MITUTOYO AT115-1000 linear encoder, 5 um counts, no noise
    velocity_filter_hz: 0.0                 # DAQ: v = raw backward difference of the counts per 1 ms tick
    acceleration_filter_hz: 0.0             # DAQ: a = raw difference of that v (record only, no law reads it)
    pressure_noise_std_pa: 300.0            # record channels only (the rig has no pressure sensors)
    pressure_adc_bits: 12                   # PCL-711B: 12-bit A/D
    pressure_full_scale_pa: 1.0e+06         # 0..10 bar absolute transducers (LSB 244 Pa)
    seed: 0
    # initial state: homing -- paper sec. IV
    initial_position_m: 0.0                 # x1(0) = 0, retracted
    initial_pressure_1_gauge_pa: 0.0        # P1(0) = Patm
    initial_pressure_2_gauge_pa: 6.0e+05    # P2(0) = PS
    initial_valve_voltage_v: 0.0            # homing command: supply -> chamber 2, chamber 1 -> exhaust
    # numerics
    pressure_floor_pa: 1000.0
    integrator_max_substep_s: 5.0e-04
