"""The simulated rigs are not their data sheets, and no controller knows the rig.

Each bench's parameter class holds the papers' and the catalogues' values as its
defaults: the data sheet. Every rig preset differs from it in the parameters its
bench names (``PlantSpec.rig_differences``, with their reasons in
docs/plants/<bench>.md), and every shipped scenario x controller pair runs a law
whose nominal physical parameters are the data sheet's, so they differ from the
rig in each of those.
"""

from __future__ import annotations

import math

import pytest

from eh_bench.bench.compatibility import pairing
from eh_bench.bench.parameter_files import plant_model_parameters
from eh_bench.bench.scenarios import load_scenario, scenario_names
from eh_controllers.registry import CONTROLLERS, make_law
from eh_plant_sim.presets import PRESETS
from eh_plant_sim.registry import PLANTS, plant_spec

#: The smallest relative difference that counts as "differs" (the smallest the docs give is
#: the pneumatic valve's null, 60 mV off the catalogue's 5 V).
MIN_DIFFERENCE = 0.01


def _total_leakage(plant: dict) -> float:
    """Ct = C_ic + C_ec/2 + C_ip + C_ep/2 of the pump bench (Wang et al., below eq. 6)."""
    return (plant["cylinder_internal_leakage_m3_s_pa"] + 0.5 * plant["cylinder_external_leakage_m3_s_pa"]
            + plant["pump_internal_leakage_m3_s_pa"] + 0.5 * plant["pump_external_leakage_m3_s_pa"])


def _plant_value(name: str):
    return lambda plant: plant[name]


#: Per law (and bench): its nominal parameter -> how the plant's corresponding value is read.
#: A law parameter that is 0 (a compensation switched off) claims nothing and is skipped.
LAW_QUANTITIES = {
    ("guan2008_asmc", "valve_cylinder"): {
        "mass_kg": _plant_value("mass_kg"),
        "bulk_modulus_pa": _plant_value("bulk_modulus_pa"),
        "leakage_m3_s_pa": _plant_value("leakage_coefficient_m3_s_pa"),
        "flow_gain_1_m3_s_v_sqrtpa": _plant_value("valve_gain_1_m3_s_v_sqrtpa"),
        "flow_gain_2_m3_s_v_sqrtpa": _plant_value("valve_gain_2_m3_s_v_sqrtpa"),
        "valve_inverse_hz": _plant_value("valve_bandwidth_hz"),
    },
    ("wang2022_absmc_dz", "pump_cylinder"): {
        "bulk_modulus_pa": _plant_value("bulk_modulus_pa"),
        "load_force_n": _plant_value("load_force_n"),
        "total_leakage_m3_s_pa": _total_leakage,
        "dz_right_break_mv": _plant_value("deadzone_right_break_mv"),
        "dz_left_break_mv": _plant_value("deadzone_left_break_mv"),
        "dz_right_slope_rpm_mv": _plant_value("deadzone_right_slope_rpm_mv"),
        "dz_left_slope_rpm_mv": _plant_value("deadzone_left_slope_rpm_mv"),
    },
    ("huang2008_fat_amssc", "pneumatic_cylinder"): {"valve_null_voltage_v": _plant_value("valve_null_voltage_v")},
    ("pid", "pneumatic_cylinder"): {"output_offset": _plant_value("valve_null_voltage_v")},
}


def _differs(a: float, b: float) -> bool:
    return abs(a - b) > MIN_DIFFERENCE * max(abs(a), abs(b))


def _rig_presets():
    for name in PRESETS.available():
        mapping = PRESETS.load(name)
        yield name, mapping["bench"], mapping


@pytest.mark.parametrize("preset, bench, mapping", list(_rig_presets()), ids=lambda v: v if isinstance(v, str) else "")
def test_every_rig_preset_differs_from_the_data_sheet_where_its_bench_says(preset, bench, mapping):
    spec = plant_spec(bench)
    defaults = spec.build({}).params.to_mapping()
    rig = spec.build(mapping).params.to_mapping()
    assert spec.rig_differences, f"{bench} names no difference from its data sheet"
    same = [name for name in spec.rig_differences if not _differs(rig[name], defaults[name])]
    assert not same, f"{preset}: {same} equal the data sheet"


def _shipped_pairs():
    for name in scenario_names():
        scenario = load_scenario(name)
        for controller in CONTROLLERS:
            if pairing(controller, scenario.bench).runs:
                yield name, controller


@pytest.mark.parametrize("scenario_name, controller", list(_shipped_pairs()))
def test_every_shipped_pair_runs_a_law_that_knows_the_data_sheet_not_the_rig(scenario_name, controller):
    scenario = load_scenario(scenario_name)
    law = make_law(controller, {}, bench=scenario.bench)
    quantities = LAW_QUANTITIES.get((law.name, scenario.bench), {})
    spec = plant_spec(scenario.bench)
    plant = plant_model_parameters(scenario, scenario.seed)
    rig = spec.build(plant).params.to_mapping()
    datasheet = spec.build({}).params.to_mapping()
    nominal = law.config_mapping()
    checked = 0
    for law_name, plant_value in quantities.items():
        value = nominal[law_name]
        if value == 0.0:
            continue
        assert math.isclose(value, plant_value(datasheet), rel_tol=1e-9), (
            f"{controller} on {scenario_name}: {law_name} = {value!r} is not the data sheet's "
            f"{plant_value(datasheet)!r}")
        assert _differs(value, plant_value(rig)), (
            f"{controller} on {scenario_name}: {law_name} = {value!r} equals the rig's {plant_value(rig)!r}")
        checked += 1
    # every named difference the law could know is one it holds
    held = {name for name, fn in quantities.items() if nominal[name] != 0.0}
    assert checked == len(held)


def test_every_bench_names_its_differences_in_its_docs():
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs" / "plants"
    for bench, spec in PLANTS.items():
        text = (docs / f"{bench}.md").read_text()
        section = text[text.index("## The rig is not its data sheet"):]
        missing = [name for name in spec.rig_differences if f"`{name}`" not in section]
        assert not missing, f"docs/plants/{bench}.md does not give the reason for {missing}"
