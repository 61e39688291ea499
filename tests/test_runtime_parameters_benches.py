"""Run-time parameter changes on the pneumatic and the pump bench (docs/faults.md).

The valve bench's counterpart is tests/test_faults.py; these are the same checks for
PneumaticCylinderModel and PumpCylinderModel: state kept across a change, the
dynamics changed as the physics says, invalid and start-up-only changes refused,
scenario ``set`` events applied at their tick, in-process runs deterministic.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from eh_bench.bench.inprocess import simulate
from eh_bench.bench.scenarios import load_scenario
from eh_plant_sim.events import EventError, EventScheduler, parse_scenario_events
from eh_plant_sim.faults import FaultLayer
from eh_plant_sim.models.pneumatic_cylinder import PneumaticCylinderModel, PneumaticCylinderParams
from eh_plant_sim.models.pump_cylinder import RPM_TO_RAD_S, PumpCylinderModel, PumpCylinderParams
from eh_plant_sim.presets import PRESETS

from model_runs import measured_run

DT = 1e-3


def preset(cls, name: str, **overrides):
    mapping = {k: v for k, v in PRESETS.load(name).items() if k != "preset"}
    mapping.update(overrides)
    return cls.from_mapping(mapping)


def pneumatic(**overrides) -> PneumaticCylinderParams:
    """The paper's and the catalogues' values (the parameter class's defaults), not the rig's:
    these tests are about changing parameters, and state the values they change from."""
    return PneumaticCylinderParams.from_mapping(overrides)


def pump(**overrides) -> PumpCylinderParams:
    """Table 1 and eq. (39) (the parameter class's defaults), as ``pneumatic``."""
    return PumpCylinderParams.from_mapping(overrides)


PN_QUIET = dict(pressure_noise_std_pa=0.0)
PU_QUIET = dict(position_noise_std_m=0.0, pressure_noise_std_pa=0.0, motor_speed_noise_std_rad_s=0.0)
# mid-stroke, both chambers between atmosphere and supply: the piston moves at once
PN_MID = dict(initial_position_m=0.3, initial_pressure_1_gauge_pa=1.0e5, initial_pressure_2_gauge_pa=2.0e5,
              initial_valve_voltage_v=5.0)
# an explicit initial state (not the equilibrium, which depends on load, area, stiffness)
PU_EXPLICIT = dict(initial_equilibrium=False, initial_pressure_a_pa=8.527e5, initial_pressure_b_pa=5.0e5,
                   initial_motor_speed_rad_s=0.0)

PN_STATE = ("time_s", "x_m", "v_m_s", "p1_pa", "p2_pa", "bristle_deflection_m", "spool", "spool_rate_1_s",
            "command_V")
PU_STATE = ("time_s", "x_m", "v_m_s", "pa_pa", "pb_pa", "motor_speed_rad_s", "bristle_deflection_m",
            "thickness_force_n", "command_V")


def pn_commands(n: int, seed: int = 3) -> list[float]:
    """Around the valve null: the piston moves both ways and reverses."""
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(0.0, 0.03, n))
    return [float(5.0 + 1.5 * math.sin(2.0 * math.pi * 4.0 * k * DT) + w) for k, w in enumerate(walk)]


def pu_commands(n: int, seed: int = 3) -> list[float]:
    """Through the dead-zone both ways, up to ~ +-4 V (~ 550 r/min)."""
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(0.0, 0.05, n))
    return [float(1.0 + 3.0 * math.sin(2.0 * math.pi * 5.0 * k * DT) + w) for k, w in enumerate(walk)]


def run(model, cmds) -> list[np.ndarray]:
    return measured_run(model, cmds, DT)


# ------------------------------------------------------------------ state continuity
def test_pneumatic_change_keeps_the_state_and_a_payload_step_acts_on_the_force_balance():
    model = PneumaticCylinderModel(pneumatic(**PN_QUIET, **PN_MID, payload_fill_rate_kg_s=0.0))
    run(model, pn_commands(200))
    before = model.true_state()
    previous = model.update_parameters({"payload_initial_kg": 16.0, "payload_final_kg": 16.0,
                                        "supply_pressure_gauge_pa": 4.0e5, "coulomb_friction_n": 20.0})
    after = model.true_state()
    assert previous == {"payload_initial_kg": 12.0, "payload_final_kg": 18.0,
                        "supply_pressure_gauge_pa": 6.0e5, "coulomb_friction_n": 30.0}
    for key in PN_STATE:
        assert after[key] == before[key], key
    assert after["payload_kg"] == 16.0 and before["payload_kg"] == 12.0
    assert after["ps_pa"] == 4.0e5 + after["patm_pa"]
    # the payload step: the same net force on 4 kg more (the friction change is in the net force)
    p = model.params
    net_before = before["a_m_s2"] * before["moving_mass_kg"] + before["friction_force_n"]
    net_after = after["a_m_s2"] * after["moving_mass_kg"] + after["friction_force_n"]
    assert after["moving_mass_kg"] == pytest.approx(before["moving_mass_kg"] + 4.0, rel=1e-12)
    assert net_after == pytest.approx(net_before, rel=1e-9, abs=1e-9)
    assert p.payload_kg(model.time_s + 10.0) == 16.0
    model.step(5.0, DT)
    assert model.time_s == pytest.approx(before["time_s"] + DT, abs=1e-15)
    assert abs(model.true_state()["x_m"] - before["x_m"]) < 5e-3  # continuous: no jump


def test_pump_change_keeps_the_state_and_a_load_step_acts_on_the_force_balance():
    model = PumpCylinderModel(pump(**PU_QUIET))
    run(model, pu_commands(200))
    before = model.true_state()
    previous = model.update_parameters({"load_force_n": 5.0e4, "bulk_modulus_pa": 3.0e8,
                                        "chamber_volume_a_m3": 5.0e-4, "motor_max_speed_rpm": 800.0,
                                        "pump_internal_leakage_m3_s_pa": 1.4e-10})
    after = model.true_state()
    assert previous == {"load_force_n": 4.0e4, "bulk_modulus_pa": 6.5e8, "chamber_volume_a_m3": 4.575e-4,
                        "motor_max_speed_rpm": 3000.0, "pump_internal_leakage_m3_s_pa": 7e-11}
    for key in PU_STATE:
        assert after[key] == before[key], key
    if after["end_stop_contact"] == 0.0:
        assert after["a_m_s2"] == pytest.approx(before["a_m_s2"] - 1.0e4 / model.params.mass_kg, abs=1e-9)
    model.step(1.0, DT)
    assert model.time_s == pytest.approx(before["time_s"] + DT, abs=1e-15)
    assert abs(model.true_state()["x_m"] - before["x_m"]) < 1e-4  # continuous: no jump
    assert math.isfinite(model.true_state()["pa_pa"])


# -------------------------------------- a change at t = 0 equals the model built with it
# every parameter that may change while running, with a value whose effect shows within
# the run. Not listed: valve_null_voltage_v and atmospheric_pressure_pa, which reset()
# also reads (spool start, absolute initial pressures), so t = 0 differs by construction;
# and the pressure-limit parameters (pneumatic laminar_pressure_ratio, pressure_floor_pa;
# pump relief_*, cavitation_pressure_pa, check_valve_cracking_pa), whose effect needs
# pressure ratios or pressures these short runs do not reach.
PN_RUNTIME = {
    "piston_area_1_m2": 1.3e-3,
    "piston_area_2_m2": 0.9e-3,
    "stroke_m": 0.45,                      # end stop reached within the run
    "dead_volume_1_m3": 2.5e-5,
    "dead_volume_2_m3": 3.0e-5,
    "inclination_rad": 0.4,
    "piston_rod_mass_kg": 3.0,
    "payload_initial_kg": 15.0,
    "payload_final_kg": 12.02,             # full after 0.04 s at 0.5 kg/s
    "payload_fill_rate_kg_s": 3.0,
    "payload_fill_start_s": 0.05,
    "coulomb_friction_n": 10.0,
    "static_friction_n": 70.0,
    "stribeck_velocity_m_s": 0.05,
    "viscous_friction_n_s_m": 300.0,
    "bristle_stiffness_n_m": 4.0e5,
    "bristle_damping_n_s_m": 1.5e3,
    "supply_pressure_gauge_pa": 4.0e5,
    "supply_temperature_k": 330.0,
    "heat_capacity_ratio": 1.3,
    "gas_constant_j_kg_k": 300.0,
    "polytropic_index": 1.2,
    "valve_nominal_flow_l_min": 350.0,
    "critical_pressure_ratio": 0.4,
    "valve_underlap": 0.05,
    "valve_bandwidth_hz": 30.0,
    "valve_damping_ratio": 0.4,
    "velocity_filter_hz": 50.0,
    "acceleration_filter_hz": 100.0,
    "pressure_noise_std_pa": 2.0e3,
    "pressure_adc_bits": 8,
    "pressure_full_scale_pa": 2.0e6,
    "integrator_max_substep_s": 5e-5,
}
PU_RUNTIME = {
    "piston_area_m2": 0.12,
    "stroke_m": 1.0e-5,                    # end stops at +-5 um, reached within the run
    "mass_kg": 900.0,
    "viscous_damping_n_s_m": 5.0e5,
    "spring_stiffness_n_m": 5.0e7,
    "load_force_n": 3.0e4,
    "bulk_modulus_pa": 1.0e9,
    "chamber_volume_a_m3": 5.0e-4,
    "chamber_volume_b_m3": 4.3e-4,
    "pump_displacement_m3_rev": 1.2e-5,
    "pump_internal_leakage_m3_s_pa": 3e-10,
    "pump_external_leakage_m3_s_pa": 8e-11,
    "cylinder_internal_leakage_m3_s_pa": 2e-10,
    "cylinder_external_leakage_m3_s_pa": 5e-11,
    "motor_time_constant_s": 0.02,
    "motor_max_speed_rpm": 200.0,
    "deadzone_right_break_mv": 300.0,
    "deadzone_left_break_mv": -300.0,
    "deadzone_right_slope_rpm_mv": 0.3,
    "deadzone_left_slope_rpm_mv": 0.05,
    "accumulator_pressure_pa": 7.0e5,
    "check_valve_conductance_m3_s_pa": 5e-9,
    "coulomb_friction_n": 800.0,
    "static_friction_n": 3000.0,
    "stribeck_velocity_m_s": 2e-5,
    "bristle_stiffness_n_m": 3e7,
    "bristle_damping_n_s_m": 1e4,
    "roll_eccentricity_force_n": 5e3,
    "entry_thickness_force_std_n": 2e3,
    "position_resolution_m": 1e-6,
    "position_noise_std_m": 1e-6,
    "observer_bandwidth_hz": 30.0,
    "pressure_noise_std_pa": 2e4,
    "pressure_adc_bits": 10,
    "pressure_full_scale_pa": 5e6,
    "motor_speed_noise_std_rad_s": 1.0,
    "integrator_max_substep_s": 2e-5,
}


def _same_as_startup(make, base, name, value, cmds):
    changed = make(base)
    changed.update_parameters({name: value})
    fresh = make({**base, name: value})
    a, b = run(changed, cmds), run(fresh, cmds)
    assert np.array_equal(np.array(a), np.array(b))
    assert changed.true_state() == fresh.true_state()
    plain = make(base)  # and the change made a difference (the test can fail)
    readings = run(plain, cmds)
    assert not np.array_equal(np.array(readings), np.array(a)) or plain.true_state() != changed.true_state()


@pytest.mark.parametrize("name, value", list(PN_RUNTIME.items()))
def test_pneumatic_change_at_start_equals_startup_parameters(name, value):
    _same_as_startup(lambda kw: PneumaticCylinderModel(pneumatic(**kw)), {**PN_QUIET, **PN_MID}, name, value,
                     pn_commands(150))


# the roll-gap disturbance's frequency, phase and correlation time show only with a disturbance
PU_ROLLING = dict(roll_eccentricity_force_n=5e3, entry_thickness_force_std_n=2e3)
PU_RUNTIME_ROLLING = {
    "roll_speed_hz": 3.0,
    "roll_eccentricity_phase_rad": 1.0,
    "entry_thickness_correlation_s": 0.01,
}


@pytest.mark.parametrize("name, value", list(PU_RUNTIME.items()))
def test_pump_change_at_start_equals_startup_parameters(name, value):
    _same_as_startup(lambda kw: PumpCylinderModel(pump(**kw)), {**PU_QUIET, **PU_EXPLICIT}, name, value,
                     pu_commands(150))


@pytest.mark.parametrize("name, value", list(PU_RUNTIME_ROLLING.items()))
def test_pump_disturbance_change_at_start_equals_startup_parameters(name, value):
    _same_as_startup(lambda kw: PumpCylinderModel(pump(**kw)), {**PU_QUIET, **PU_EXPLICIT, **PU_ROLLING}, name,
                     value, pu_commands(150))


def test_pneumatic_spool_and_velocity_filter_caches_are_rebuilt():
    """A mid-run change of the spool lag and of the DAQ's velocity filter acts from the next tick on."""
    a = PneumaticCylinderModel(pneumatic(**PN_QUIET, **PN_MID, velocity_filter_hz=100.0))
    b = PneumaticCylinderModel(pneumatic(**PN_QUIET, **PN_MID, velocity_filter_hz=100.0))
    cmds = pn_commands(200)
    run(a, cmds[:100])
    run(b, cmds[:100])
    a.update_parameters({"valve_bandwidth_hz": 20.0, "velocity_filter_hz": 10.0})
    ra, rb = run(a, cmds[100:]), run(b, cmds[100:])
    assert not np.array_equal(np.array(ra)[:, 1], np.array(rb)[:, 1])  # filtered velocity differs
    assert a.true_state()["spool"] != b.true_state()["spool"]


# ----------------------------------------------------------------- physics of a change
def test_pneumatic_supply_drop_lowers_the_flow_and_the_force():
    # choked supply edge: mdot = Ke o Ps, so the flow into chamber 1 scales with the absolute supply
    start = dict(PN_QUIET, initial_position_m=0.3, initial_pressure_1_gauge_pa=0.0, initial_pressure_2_gauge_pa=0.0,
                 initial_valve_voltage_v=9.0)  # supply -> 1 open, chamber 1 at the atmosphere
    model = PneumaticCylinderModel(pneumatic(**start))
    model.step(9.0, DT)
    st = model.true_state()
    assert st["spool"] > 0.5 and st["p1_pa"] < 0.5 * st["ps_pa"]
    model.update_parameters({"supply_pressure_gauge_pa": 3.0e5})
    low = model.true_state()
    assert low["ps_pa"] == 3.0e5 + low["patm_pa"]
    assert low["p1_pa"] < 0.528 * low["ps_pa"]  # still choked at the lower supply
    q_drop = low["mass_flow_1_kg_s"] / st["mass_flow_1_kg_s"]
    assert q_drop == pytest.approx(low["ps_pa"] / st["ps_pa"], rel=1e-3)
    # the piston then runs slower than on a twin at the full supply
    twin = PneumaticCylinderModel(pneumatic(**start))
    twin.step(9.0, DT)
    for _ in range(60):
        model.step(9.0, DT)
        twin.step(9.0, DT)
    assert model.true_state()["v_m_s"] < 0.9 * twin.true_state()["v_m_s"]

    # the largest force: homing, held at x = 0 with P2 = PS. A supply drop below P2 is
    # accepted (start-up only check) and P2 is cut to the new supply by the next step.
    home = PneumaticCylinderModel(pneumatic(**PN_QUIET))
    for _ in range(50):
        home.step(0.0, DT)
    f_full = home.true_state()["force_n"]
    assert f_full == pytest.approx(-6.0e5 * home.params.piston_area_2_m2, rel=1e-3)
    home.update_parameters({"supply_pressure_gauge_pa": 3.0e5})
    home.step(0.0, DT)
    st = home.true_state()
    assert st["p2_pa"] <= st["ps_pa"] and st["pressure_clamps"] > 0
    for _ in range(50):
        home.step(0.0, DT)
    st = home.true_state()
    assert st["force_n"] == pytest.approx(-3.0e5 * home.params.piston_area_2_m2, rel=1e-3)
    assert st["x_m"] == 0.0
    # reset() after the drop: the homing P2(0) = PS is the supply now
    home.reset()
    assert home.true_state()["p2_pa"] == home.true_state()["ps_pa"]


def test_pump_motor_speed_limit_caps_the_motor_speed():
    model = PumpCylinderModel(pump(**PU_QUIET))
    for _ in range(40):
        model.step(10.0, DT)  # set-point 0.1364 (10000 - 27.92) = 1360 r/min
    st = model.true_state()
    assert st["motor_setpoint_rad_s"] == pytest.approx(0.1364 * (10000.0 - 27.92) * RPM_TO_RAD_S, rel=1e-12)
    assert st["motor_speed_rad_s"] > 1300.0 * RPM_TO_RAD_S
    q_before = st["pump_flow_m3_s"]
    model.update_parameters({"motor_max_speed_rpm": 500.0})
    assert model.true_state()["motor_speed_rad_s"] == st["motor_speed_rad_s"]  # no jump: a lag
    for _ in range(40):  # > 13 time constants of 3 ms
        model.step(10.0, DT)
        assert model.true_state()["motor_speed_rad_s"] < st["motor_speed_rad_s"]
    st = model.true_state()
    assert st["motor_setpoint_rad_s"] == 500.0 * RPM_TO_RAD_S
    assert st["motor_speed_rad_s"] == pytest.approx(500.0 * RPM_TO_RAD_S, rel=1e-4)
    assert st["pump_flow_m3_s"] == pytest.approx(q_before * 500.0 / 1360.0, rel=0.02)
    # and back: the lag climbs again
    model.update_parameters({"motor_max_speed_rpm": 3000.0})
    model.step(10.0, DT)
    assert model.true_state()["motor_speed_rad_s"] > 500.0 * RPM_TO_RAD_S


def test_pump_motor_time_constant_changed_mid_run_is_the_exact_lag():
    model = PumpCylinderModel(pump(**PU_QUIET))
    run(model, [2.0] * 50)
    model.update_parameters({"motor_time_constant_s": 0.03})
    w0 = model.true_state()["motor_speed_rad_s"]
    model.step(5.0, DT)
    ws = model.speed_setpoint_rad_s(5.0)
    assert model.true_state()["motor_speed_rad_s"] == pytest.approx(ws + (w0 - ws) * math.exp(-DT / 0.03),
                                                                     rel=1e-12)


# ------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("make, changes, needle", [
    (lambda: PneumaticCylinderModel(pneumatic()), {"static_friction_n": 10.0}, "static_friction_n"),
    (lambda: PneumaticCylinderModel(pneumatic()), {"supply_pressure_gauge_pa": -1.0}, "supply_pressure_gauge_pa"),
    (lambda: PneumaticCylinderModel(pneumatic()), {"coulomb_friction_n": 5.0, "payload_final_kg": 1.0},
     "payload_final_kg"),
    (lambda: PneumaticCylinderModel(pneumatic()), {"stroke_mm": 1.0}, "stroke_mm"),
    (lambda: PumpCylinderModel(pump()), {"motor_max_speed_rpm": 0.0}, "motor_max_speed_rpm"),
    (lambda: PumpCylinderModel(pump()), {"bulk_modulus_pa": 2.0e8, "deadzone_left_break_mv": 10.0},
     "deadzone_left_break_mv"),
    # a load the relief valve cannot hold at the start position: refused, physically right
    (lambda: PumpCylinderModel(pump()), {"load_force_n": 2.0e6}, "initial_pressure_a_pa"),
])
def test_invalid_change_is_refused_naming_the_parameter_and_changes_nothing(make, changes, needle):
    model, twin = make(), make()
    cmds = [7.0] * 30 if isinstance(model, PneumaticCylinderModel) else [2.0] * 30
    run(model, cmds)
    run(twin, cmds)
    params, state = model.params, model.true_state()
    with pytest.raises(ValueError, match=needle):
        model.update_parameters(changes)
    assert model.params is params and model.true_state() == state
    assert np.array_equal(np.array(run(model, cmds)), np.array(run(twin, cmds)))
    assert model.true_state() == twin.true_state()


@pytest.mark.parametrize("make, name, value", [
    (PneumaticCylinderModel, "seed", 1),
    (PneumaticCylinderModel, "initial_pressure_2_gauge_pa", 3.0e5),
    (PneumaticCylinderModel, "initial_valve_voltage_v", 5.0),
    (PneumaticCylinderModel, "position_resolution_m", 1e-5),
    (PumpCylinderModel, "seed", 1),
    (PumpCylinderModel, "initial_equilibrium", False),
    (PumpCylinderModel, "initial_motor_speed_rad_s", 1.0),
])
def test_startup_only_parameter_is_refused(make, name, value):
    model = make()
    params = model.params
    assert name in make.startup_only_parameters
    with pytest.raises(ValueError, match=rf"'{name}'.*act only at reset"):
        model.update_parameters({name: value})
    assert model.params is params
    bench = make.bench
    with pytest.raises(EventError, match=rf"parameter '{name}' acts only at reset"):
        parse_scenario_events([{"time_s": 1.0, "set": {name: value}}], bench, 10.0)


def test_initial_pressure_above_the_supply_is_refused_at_start_up():
    params = PneumaticCylinderParams(initial_pressure_2_gauge_pa=7.0e5)  # the relation is a start-up check
    with pytest.raises(ValueError, match=r"'initial_pressure_2_gauge_pa' = 700000.0 out of range.*"
                                         r"supply_pressure_gauge_pa \(600000\)"):
        PneumaticCylinderModel(params)
    with pytest.raises(ValueError, match="initial_pressure_1_gauge_pa"):
        PneumaticCylinderModel(PneumaticCylinderParams(initial_pressure_1_gauge_pa=-1.0e5, pressure_floor_pa=5.0e4))


# ----------------------------------------------------------------- scheduled events
@pytest.mark.parametrize("make, change, command", [
    (lambda: PneumaticCylinderModel(pneumatic()), {"supply_pressure_gauge_pa": 3.0e5, "payload_initial_kg": 14.0},
     0.0),
    (lambda: PumpCylinderModel(pump()), {"motor_max_speed_rpm": 400.0, "load_force_n": 4.5e4}, 2.0),
])
def test_set_event_applies_at_its_tick_through_the_fault_layer(make, change, command):
    layer = FaultLayer(make())
    initial = layer.params
    scheduler = EventScheduler([{"time_s": 0.05, "set": change}], layer)
    for k in range(80):
        records = scheduler.due(k, k * DT)
        if k < 50:
            assert records == [] and layer.params is initial
        elif k == 50:
            assert [(r["tick"], r["action"], r["target"]) for r in records] == [(50, "set", n) for n in change]
            assert {r["target"]: r["value"] for r in records} == change
            assert {r["target"]: r["previous"] for r in records} == {n: getattr(initial, n) for n in change}
        layer.measure()
        layer.step(command, DT)
        assert all(math.isfinite(v) for v in layer.true_state().values())
    for name, value in change.items():
        assert getattr(layer.params, name) == value
    # reset: start-up parameters back (the homing P2(0) = PS is valid again), state from the start
    layer.reset()
    assert layer.params == initial and layer.time_s == 0.0
    fresh = make()
    assert layer.true_state() == fresh.true_state()


# ------------------------------------------------------------ in-process scenarios
@pytest.mark.parametrize("name, duration, event, tick", [
    ("huang2008-step", 1.2, {"time_s": 0.6, "set": {"supply_pressure_gauge_pa": 4.0e5, "payload_initial_kg": 15.0,
                                                    "payload_final_kg": 18.0}}, 600),
    ("wang2022-s-curve", 1.0, {"time_s": 0.5, "set": {"load_force_n": 5.0e4, "motor_max_speed_rpm": 1000.0,
                                                      "bulk_modulus_pa": 4.0e8}}, 500),
])
def test_scenario_with_a_mid_run_set_event_is_deterministic_and_finite(name, duration, event, tick):
    nominal = load_scenario(name)
    scenario = dataclasses.replace(
        nominal, events=parse_scenario_events([event], nominal.bench, nominal.duration_s))
    controller = scenario.default_controller
    a = simulate(scenario, controller, duration_s=duration)
    b = simulate(scenario, controller, duration_s=duration)
    assert np.array_equal(a.state, b.state) and np.array_equal(a.command, b.command)
    assert np.array_equal(a.estimates, b.estimates)
    assert a.events == b.events
    assert [(r["tick"], r["action"]) for r in a.events] == [(tick, "set")] * len(event["set"])
    assert np.isfinite(a.state).all() and np.isfinite(a.command).all() and np.isfinite(a.estimates).all()
    # transparent until the event: the unchanged scenario, tick for tick; then different
    plain = simulate(nominal, controller, duration_s=tick * DT + 0.05)
    assert np.array_equal(a.state[:tick], plain.state[:tick])
    assert not np.array_equal(a.state[tick:tick + 50], plain.state[tick:tick + 50])
