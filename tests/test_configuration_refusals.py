"""A bad configuration of any plant or law is refused, with the parameter named.

One table for every parameter class: a misspelt name, a wrong type, a value out of its
range, or one that contradicts another parameter (the friction's ordering, a volume
smaller than the swept one, an initial state outside the stroke or the supply). Each
must raise ValueError whose message names the parameter. Each configuration is built
the way its own module's tests build it: the pneumatic plant as a model, since its
initial pressures are checked against the supply when the model is built; the pump
and PID parameters from keywords; the others from a flat mapping, as a parameter file
gives it.
"""

from __future__ import annotations

import math

import pytest

from eh_controllers.laws.guan2008_asmc import Guan2008Params
from eh_controllers.laws.huang2008_fat_amssc import Huang2008Params
from eh_controllers.laws.pid import PidParams
from eh_plant_sim.models.pneumatic_cylinder import PneumaticCylinderModel, PneumaticCylinderParams
from eh_plant_sim.models.pump_cylinder import PumpCylinderParams
from eh_plant_sim.models.valve_cylinder import ValveCylinderParams

BUILD = {
    "valve_cylinder": ValveCylinderParams.from_mapping,
    "pneumatic_cylinder": lambda mapping: PneumaticCylinderModel(PneumaticCylinderParams.from_mapping(mapping)),
    "pump_cylinder": lambda mapping: PumpCylinderParams(**mapping),
    "asmc": Guan2008Params.from_mapping,
    "fat-amssc": Huang2008Params.from_mapping,
    "pid": lambda mapping: PidParams(**mapping),
}

#: (what, configuration, the name the error must give)
REFUSED = [
    # valve_cylinder
    ("valve_cylinder", {"mass_kgg": 100.0}, "mass_kgg"),
    ("valve_cylinder", {"mass_kg": "heavy"}, "mass_kg"),
    ("valve_cylinder", {"mass_kg": True}, "mass_kg"),
    ("valve_cylinder", {"seed": 1.5}, "seed"),
    ("valve_cylinder", {"adc_bits": 12.0}, "adc_bits"),
    ("valve_cylinder", {"static_friction_n": 30.0}, "static_friction_n"),  # below the Coulomb friction
    ("valve_cylinder", {"coulomb_friction_n": 0.0}, "coulomb_friction_n"),  # breakaway without sliding friction
    ("valve_cylinder", {"stribeck_velocity_m_s": 0.0}, "stribeck_velocity_m_s"),
    ("valve_cylinder", {"bristle_stiffness_n_m": 0.0}, "bristle_stiffness_n_m"),
    ("valve_cylinder", {"position_range_m": 0.0}, "position_range_m"),
    ("valve_cylinder", {"initial_pressures_equilibrium": 1}, "initial_pressures_equilibrium"),
    ("valve_cylinder", {"volume_1_m3": -2.2e-4}, "volume_1_m3"),
    ("valve_cylinder", {"volume_2_m3": 1e-4}, "volume_2_m3"),  # smaller than the swept half volume
    ("valve_cylinder", {"mass_kg": float("nan")}, "mass_kg"),
    ("valve_cylinder", {"bulk_modulus_pa": 0.0}, "bulk_modulus_pa"),
    ("valve_cylinder", {"initial_position_m": 0.2}, "initial_position_m"),
    ("valve_cylinder", {"return_pressure_pa": 7e6}, "return_pressure_pa"),
    ("valve_cylinder", {"external_force_n": 1e4}, "external_force_n"),
    # pneumatic_cylinder
    ("pneumatic_cylinder", {"stroke_mm": 1.0}, "stroke_mm"),
    ("pneumatic_cylinder", {"stroke_m": "long"}, "stroke_m"),
    ("pneumatic_cylinder", {"seed": 1.5}, "seed"),
    ("pneumatic_cylinder", {"piston_area_2_m2": 2e-3}, "piston_area_2_m2"),
    ("pneumatic_cylinder", {"static_friction_n": 10.0}, "static_friction_n"),
    ("pneumatic_cylinder", {"coulomb_friction_n": 0.0}, "coulomb_friction_n"),
    ("pneumatic_cylinder", {"stribeck_velocity_m_s": 0.0}, "stribeck_velocity_m_s"),
    ("pneumatic_cylinder", {"bristle_stiffness_n_m": 0.0}, "bristle_stiffness_n_m"),
    ("pneumatic_cylinder", {"bristle_damping_n_s_m": -1.0}, "bristle_damping_n_s_m"),
    ("pneumatic_cylinder", {"friction_smoothing_velocity_m_s": 1e-3}, "friction_smoothing_velocity_m_s"),
    ("pneumatic_cylinder", {"payload_final_kg": 10.0}, "payload_final_kg"),
    ("pneumatic_cylinder", {"laminar_pressure_ratio": 0.5}, "laminar_pressure_ratio"),
    ("pneumatic_cylinder", {"initial_position_m": 1.5}, "initial_position_m"),
    ("pneumatic_cylinder", {"initial_pressure_2_gauge_pa": 7e5}, "initial_pressure_2_gauge_pa"),
    ("pneumatic_cylinder", {"valve_nominal_flow_l_min": 0.0}, "valve_nominal_flow_l_min"),
    ("pneumatic_cylinder", {"heat_capacity_ratio": float("nan")}, "heat_capacity_ratio"),
    # pump_cylinder
    ("pump_cylinder", {"static_friction_n": 1000.0}, "static_friction_n"),               # F_s < F_c
    ("pump_cylinder", {"coulomb_friction_n": 0.0}, "coulomb_friction_n"),                # F_s > 0 needs F_c > 0
    ("pump_cylinder", {"stribeck_velocity_m_s": 0.0}, "stribeck_velocity_m_s"),
    ("pump_cylinder", {"bristle_stiffness_n_m": 0.0}, "bristle_stiffness_n_m"),
    ("pump_cylinder", {"bristle_damping_n_s_m": -1.0}, "bristle_damping_n_s_m"),
    ("pump_cylinder", {"chamber_volume_a_m3": 3.0e-4}, "chamber_volume_a_m3"),
    ("pump_cylinder", {"deadzone_left_break_mv": 5.0}, "deadzone_left_break_mv"),
    ("pump_cylinder", {"initial_position_m": 0.004}, "initial_position_m"),
    ("pump_cylinder", {"initial_pressure_b_pa": 9.8e6}, "initial_pressure"),
    ("pump_cylinder", {"accumulator_pressure_pa": 9.7e6}, "accumulator_pressure_pa"),
    ("pump_cylinder", {"mass_kg": -1.0}, "mass_kg"),
    # asmc
    ("asmc", {"lamda_per_s": 6.0}, "lamda_per_s"),
    ("asmc", {"mass_kg": "100"}, "mass_kg"),
    ("asmc", {"mass_kg": True}, "mass_kg"),
    ("asmc", {"adaptation": 1}, "adaptation"),
    ("asmc", {"mass_kg": -1.0}, "mass_kg"),
    ("asmc", {"delta": 0.0}, "delta"),
    ("asmc", {"mass_range_kg": [120.0, 80.0]}, "mass_range_kg"),
    ("asmc", {"bulk_modulus_range_pa": [8e8, 9e8]}, "bulk_modulus_pa"),  # nominal outside its range
    ("asmc", {"gamma_phi": [1.0]}, "gamma_phi"),
    ("asmc", {"gamma_theta_a": [1.0, 1.0, 1.0, 1.0, -1.0]}, "gamma_theta_a"),
    ("asmc", {"integral_rule": "simpson"}, "integral_rule"),
    ("asmc", {"l1_m": 0.8}, "l1_m"),
    ("asmc", {"volume_1_m3": 1e-3}, "volume_1_m3"),  # beta1 = 1.14 m > B1
    ("asmc", {"lambda_per_s": float("inf")}, "lambda_per_s"),
    # fat-amssc
    ("fat-amssc", {"k1": 10.0}, "k1"),
    ("fat-amssc", {"k1_per_s": -1.0}, "k1_per_s"),
    ("fat-amssc", {"c_gain": 0.0}, "c_gain"),
    ("fat-amssc", {"q_f": "fast"}, "q_f"),
    ("fat-amssc", {"sigma_2": -0.1}, "sigma_2"),
    ("fat-amssc", {"fourier_terms": 6}, "fourier_terms"),
    ("fat-amssc", {"fourier_terms": 7.0}, "fourier_terms"),
    ("fat-amssc", {"initial_weights_f": [1.0, 0.0]}, "initial_weights_f"),
    ("fat-amssc", {"adaptation": 1}, "adaptation"),
    ("fat-amssc", {"valve_null_voltage_v": 11.0}, "valve_null_voltage_v"),
    ("fat-amssc", {"command_min_v": 10.0}, "command_min_v"),
    ("fat-amssc", {"basis_frequency_rad_s": float("inf")}, "basis_frequency_rad_s"),
    # pid
    ("pid", {"kp_per_m": -1.0}, "kp_per_m"),
    ("pid", {"derivative_filter_s": math.nan}, "derivative_filter_s"),
    ("pid", {"derivative_on": "both"}, "derivative_on"),
    ("pid", {"command_limits": (1.0, -1.0)}, "command_limits"),
    ("pid", {"command_limits": (0.0, 1.0), "output_offset": 2.0}, "output_offset"),
    ("pid", {"command_name": ""}, "command_name"),
]


@pytest.mark.parametrize("what, mapping, name", REFUSED)
def test_bad_configuration_is_refused_naming_the_parameter(what, mapping, name):
    with pytest.raises(ValueError, match=name):
        BUILD[what](mapping)
