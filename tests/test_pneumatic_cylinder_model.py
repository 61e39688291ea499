"""Tests of the pneumatic cylinder plant (Huang & Tsai 2008), eh_plant_sim.models.pneumatic_cylinder."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from eh_plant_sim.presets import PRESETS
from eh_plant_sim.models import pneumatic_cylinder as pc
from eh_plant_sim.models.integration import second_order_lag_transition
from eh_plant_sim.models.pneumatic_cylinder import (
    ANR_DENSITY_KG_M3,
    PneumaticCylinderModel,
    PneumaticCylinderParams,
    benchmark,
    flow_function,
    paper_gamma,
)
from eh_plant_sim.registry import make_plant, plant_spec

from model_runs import held_input_reference, stepped_model

QUIET = dict(pressure_noise_std_pa=0.0, pressure_adc_bits=0, position_resolution_m=0.0)
PA = 101325.0
PS_ABS = 6e5 + PA


def make(**kw) -> PneumaticCylinderModel:
    return PneumaticCylinderModel(PneumaticCylinderParams(**kw))


# ---------------------------------------------------------------- reference ODE
def reference_rhs(p: PneumaticCylinderParams):
    """Independent restatement of the model ODE (7 states incl. the seal and the spool) for solve_ivp.

    Force balance with LuGre seal friction and the payload thrust; chamber law
    dP/dt = n R T/V mdot - n P/V dV/dt; ISO 6358 edge flows with the laminar end;
    underlapped 5/3 spool behind a second-order lag. Valid away from the end stops.
    """
    A1, A2, L = p.piston_area_1_m2, p.piston_area_2_m2, p.stroke_m
    Pa, Ps = p.atmospheric_pressure_pa, p.supply_pressure_gauge_pa + p.atmospheric_pressure_pa
    k, R, T, n = p.heat_capacity_ratio, p.gas_constant_j_kg_k, p.supply_temperature_k, p.polytropic_index
    b, rl, d = p.critical_pressure_ratio, p.laminar_pressure_ratio, p.valve_underlap
    Fc, Fs, vs = p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s
    sigma0, sigma1, sigma2 = p.bristle_stiffness_n_m, p.bristle_damping_n_s_m, p.viscous_friction_n_s_m
    # Cd*Ao_max from the nominal flow: 700 l/min ANR through one edge at 6 -> 5 bar gauge
    flux_c = math.sqrt(k / (R * T)) * (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))

    def phi(r):
        if r <= b:
            return 1.0
        if r <= rl:
            return math.sqrt(1 - ((r - b) / (1 - b)) ** 2)
        return math.sqrt(1 - ((rl - b) / (1 - b)) ** 2) * (1 - r) / (1 - rl)

    area = p.valve_nominal_flow_l_min / 60000 * ANR_DENSITY_KG_M3 / (flux_c * (6e5 + Pa) * phi((5e5 + Pa) / (6e5 + Pa)))
    Ke = area * flux_c
    wn, zeta = 2 * math.pi * p.valve_bandwidth_hz, p.valve_damping_ratio

    def q(pa, pb):  # signed mass flow a -> b of one fully open edge
        return Ke * pa * phi(pb / pa) if pa >= pb else -Ke * pb * phi(pa / pb)

    t_end = p.payload_fill_start_s + (p.payload_final_kg - p.payload_initial_kg) / p.payload_fill_rate_kg_s

    def f(t, y, u):
        x, v, p1, p2, z, s, sd = y
        se = max(-1.0, min(1.0, s))
        oa = min(1.0, max(0.0, (se + d) / (1 + d)))
        ob = min(1.0, max(0.0, (d - se) / (1 + d)))
        m1 = oa * q(Ps, p1) - ob * q(p1, Pa)
        m2 = ob * q(Ps, p2) - oa * q(p2, Pa)
        filling = p.payload_fill_start_s <= t < t_end
        payload = p.payload_initial_kg + p.payload_fill_rate_kg_s * (min(t, t_end) - p.payload_fill_start_s) \
            if t >= p.payload_fill_start_s else p.payload_initial_kg
        M = p.piston_rod_mass_kg + payload
        Md = p.payload_fill_rate_kg_s if filling else 0.0
        # LuGre (Canudas de Wit et al. 1995): bristle z, Stribeck curve g(v)
        g = Fc + (Fs - Fc) * math.exp(-(v / vs) ** 2)
        dz = v - sigma0 * abs(v) * z / g
        ff = sigma0 * z + sigma1 * dz + sigma2 * v
        a = (p1 * A1 - p2 * A2 - Pa * (A1 - A2) - ff - Md * v) / M - 9.80665 * math.sin(p.inclination_rad)
        V1 = p.dead_volume_1_m3 + A1 * x
        V2 = p.dead_volume_2_m3 + A2 * (L - x)
        ds_target = (u - p.valve_null_voltage_v) / 5.0
        return [v, a, (n * R * T * m1 - n * p1 * A1 * v) / V1, (n * R * T * m2 + n * p2 * A2 * v) / V2, dz,
                sd, wn * wn * (ds_target - s) - 2 * zeta * wn * sd]

    return f


def command_sequence(t: float) -> float:
    """Sine plus a square wave around the centre: reversals, spool steps, keeps 0.40 < x < 0.55 m."""
    return 5.0 + 0.5 * math.sin(2 * math.pi * 0.8 * t) + (0.35 if (t % 0.6) < 0.3 else -0.35)


def slow_reversals(t: float) -> float:
    """A slow sine around the centre: the piston stops at each reversal, sticks, breaks away (stick-slip)."""
    return 5.0 + 0.1 * math.sin(math.pi * t)


#: off the stops, chambers part-filled, spool centred, the tank filling fast within the window
REF_KW = dict(QUIET, initial_position_m=0.4, initial_pressure_1_gauge_pa=3.0e5, initial_pressure_2_gauge_pa=3.4e5,
              initial_valve_voltage_v=5.0, payload_fill_start_s=0.2, payload_fill_rate_kg_s=5.0)
STATES = ("x_m", "v_m_s", "p1_pa", "p2_pa", "bristle_deflection_m", "spool", "spool_rate_1_s")


def run_reference(p, dt, n, command=command_sequence):
    f = reference_rhs(p)
    y = [p.initial_position_m, 0.0, p.initial_pressure_1_gauge_pa + PA, p.initial_pressure_2_gauge_pa + PA, 0.0,
         (p.initial_valve_voltage_v - 5.0) / 5.0, 0.0]
    atol = [1e-12, 1e-10, 1e-4, 1e-4, 1e-13, 1e-10, 1e-7]
    return held_input_reference(f, y, dt, n, lambda t: (command(t),), rtol=1e-10, atol=atol)


def run_model(model, dt, n, command=command_sequence):
    return stepped_model(model, dt, n, command, STATES)


@pytest.fixture(scope="module")
def reference_1ms():
    return run_reference(PneumaticCylinderParams(**REF_KW), 1e-3, 1500)


@pytest.fixture(scope="module")
def reference_stick_slip():
    return run_reference(PneumaticCylinderParams(**REF_KW), 1e-3, 3000, slow_reversals)


def test_integrator_converges_to_tight_reference(reference_1ms):
    ref = reference_1ms
    assert 0.1 < np.ptp(ref[:, 0]) and 0.0 < ref[:, 0].min() and ref[:, 0].max() < 1.0, "moves, stays off the stops"
    assert np.ptp(ref[:, 1]) > 0.8, "velocity reversals"
    fine = run_model(make(**REF_KW, integrator_max_substep_s=1e-4), 1e-3, len(ref))
    assert np.max(np.abs(fine[:, 0] - ref[:, 0])) < 5e-7           # m (measured 1.3e-7)
    assert np.max(np.abs(fine[:, 2:4] - ref[:, 2:4])) < 1.0         # Pa of ~5e5 (measured 0.15)
    assert np.max(np.abs(fine[:, 4] - ref[:, 4])) < 1e-8            # m of the seal's ~26 um (measured 1.9e-9)
    assert np.max(np.abs(fine[:, 5] - ref[:, 5])) < 1e-8                           # spool: exact discretisation


def test_default_substep_accuracy_below_encoder_resolution(reference_1ms):
    got = run_model(make(**REF_KW), 1e-3, len(reference_1ms))
    assert np.max(np.abs(got[:, 0] - reference_1ms[:, 0])) < 2e-6    # encoder step 5e-6 m (measured 0.65e-6)
    assert np.max(np.abs(got[:, 2:4] - reference_1ms[:, 2:4])) < 5.0   # pressure LSB 244 Pa (measured 0.8)
    assert np.max(np.abs(got[:, 4] - reference_1ms[:, 4])) < 2e-7     # seal deflection of ~26 um (measured 4.5e-8)


def test_stick_slip_follows_the_reference(reference_stick_slip):
    """Slow reversals: the piston sticks (pre-sliding only) at each reversal, then breaks away."""
    ref = reference_stick_slip
    stuck = np.abs(ref[:, 1]) < 1e-4
    assert 0.1 < stuck.mean() < 0.5 and np.sum(np.diff(stuck.astype(int)) == 1) >= 4, "sticks and slips"
    assert np.max(np.abs(ref[:, 4])) > 0.9 * 40.0 / 1.5e6, "the seal reaches its breakaway deflection"
    assert 0.0 < ref[:, 0].min() and ref[:, 0].max() < 1.0
    got = run_model(make(**REF_KW), 1e-3, len(ref), slow_reversals)  # default sub-steps
    assert np.max(np.abs(got[:, 0] - ref[:, 0])) < 1e-7     # m (measured 5e-9)
    assert np.max(np.abs(got[:, 1] - ref[:, 1])) < 2e-5     # m/s (measured 1.8e-6)
    assert np.max(np.abs(got[:, 2:4] - ref[:, 2:4])) < 0.1  # Pa (measured 0.007)
    assert np.max(np.abs(got[:, 4] - ref[:, 4])) < 5e-8     # m (measured 5.8e-9)


def test_long_ticks_use_substeps():
    """dt = 10 ms ticks (internal sub-steps), inclined axis, isothermal chambers, no underlap."""
    kw = dict(REF_KW, inclination_rad=0.2, polytropic_index=1.0, valve_underlap=0.0, integrator_max_substep_s=1e-4)
    p = PneumaticCylinderParams(**kw)
    ref = run_reference(p, 1e-2, 120)
    got = run_model(PneumaticCylinderModel(p), 1e-2, 120)
    assert np.ptp(ref[:, 0]) > 0.05
    assert np.max(np.abs(got[:, 0] - ref[:, 0])) < 1e-6
    assert np.max(np.abs(got[:, 2:4] - ref[:, 2:4])) < 5.0


def test_spool_transition_is_the_exact_lag():
    """The kernel's real-arithmetic transition equals integration.second_order_lag_transition."""
    for wn, zeta, h in [(628.3, 0.7, 5e-4), (628.3, 0.7, 1e-5), (200.0, 1.0, 1e-3), (300.0, 3.0, 2e-3),
                        (628.3, 0.05, 1e-3), (50.0, 1.0 + 1e-12, 1e-3)]:
        got = pc._lag_transition(wn, zeta, h)
        want = second_order_lag_transition(wn, zeta, h)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * max(1.0, wn * wn * h))


# --------------------------------------------------------------- flow law
def test_flow_function_is_the_papers_gamma_in_iso6358_form():
    """b = 0.528: phi(r) = gamma(r)/gamma_choked within 0.6 % (to r = 0.995, where it turns laminar)."""
    g_c = paper_gamma(0.0)
    assert g_c == pytest.approx(0.5787, abs=1e-4)  # the paper's "0.58"
    for r in np.linspace(0.0, 0.995, 400):
        assert flow_function(r, 0.528, 0.995) == pytest.approx(paper_gamma(r) / g_c, abs=6e-3), r
    # laminar end: linear to zero, continuous at r_lam
    assert flow_function(1.0, 0.528, 0.995) == 0.0
    assert flow_function(0.995 + 1e-12, 0.528, 0.995) == pytest.approx(flow_function(0.995, 0.528, 0.995), rel=1e-6)


def test_effective_area_reproduces_the_valves_nominal_flow():
    p = PneumaticCylinderParams()
    area = p.effective_area_m2()
    assert 1.0e-5 < area < 1.4e-5  # ~3.9 mm equivalent diameter for 700 l/min
    pu, pd = 6e5 + PA, 5e5 + PA
    mdot = area * p.choked_flux_coefficient() * pu * flow_function(pd / pu, 0.528, 0.995)
    assert mdot / ANR_DENSITY_KG_M3 * 60000 == pytest.approx(700.0, rel=1e-12)


def test_fully_open_chamber_fills_at_the_choked_rate():
    """Valve at 10 V, piston held at the stop, P1 at atmosphere: dP1/dt = n R T/V01 * Ke * Ps (choked)."""
    p = PneumaticCylinderParams(**QUIET, initial_pressure_2_gauge_pa=0.0, initial_valve_voltage_v=10.0,
                                coulomb_friction_n=2000.0, static_friction_n=2000.0)
    m = PneumaticCylinderModel(p)
    q1, q2 = m.mass_flows_kg_s()
    ke = p.effective_area_m2() * p.choked_flux_coefficient()
    assert q1 == pytest.approx(ke * PS_ABS, rel=1e-12)   # supply -> 1, choked
    assert q2 == pytest.approx(0.0, abs=1e-15)           # 2 at atmosphere -> exhaust: no drop


# --------------------------------------------------------------- invariants
@pytest.mark.parametrize("x0", [0.0, 0.37, 1.0])
def test_closed_valve_without_motion_conserves_the_air(x0):
    """Critical centre (no underlap), valve at its null, forces balanced: nothing moves, mass conserved."""
    p1g = 2.5e5
    p2g = p1g * 1.2566e-3 / 1.0556e-3   # P1g A1 = P2g A2: no net force
    m = make(**QUIET, valve_underlap=0.0, initial_valve_voltage_v=5.0, initial_position_m=x0,
             initial_pressure_1_gauge_pa=p1g, initial_pressure_2_gauge_pa=p2g, payload_fill_rate_kg_s=0.0)
    s0 = m.true_state()
    assert s0["force_n"] == pytest.approx(0.0, abs=1e-9)
    for _ in range(3000):
        m.step(5.0, 1e-3)
    s = m.true_state()
    assert s["x_m"] == pytest.approx(x0, abs=1e-12) and s["v_m_s"] == pytest.approx(0.0, abs=1e-12)
    assert s["air_mass_1_kg"] == pytest.approx(s0["air_mass_1_kg"], rel=1e-12)
    assert s["air_mass_2_kg"] == pytest.approx(s0["air_mass_2_kg"], rel=1e-12)
    assert m.time_s == pytest.approx(3.0, abs=1e-12)


def test_closed_valve_with_motion_follows_the_polytropic_law():
    """Sealed chambers, unbalanced start: the piston oscillates on the air springs; P V^n is conserved."""
    n_poly = 1.3
    m = make(**QUIET, valve_underlap=0.0, initial_valve_voltage_v=5.0, initial_position_m=0.5,
             initial_pressure_1_gauge_pa=3.0e5, initial_pressure_2_gauge_pa=2.0e5, polytropic_index=n_poly,
             integrator_max_substep_s=1e-4)
    s0 = m.true_state()
    inv0 = (s0["p1_pa"] * s0["volume_1_m3"] ** n_poly, s0["p2_pa"] * s0["volume_2_m3"] ** n_poly)
    xs = []
    for _ in range(2000):
        m.step(5.0, 1e-3)
        s = m.true_state()
        xs.append(s["x_m"])
        assert s["p1_pa"] * s["volume_1_m3"] ** n_poly == pytest.approx(inv0[0], rel=1e-7)
        assert s["p2_pa"] * s["volume_2_m3"] ** n_poly == pytest.approx(inv0[1], rel=1e-7)
    assert np.ptp(xs) > 0.02  # it did move


def test_isothermal_chamber_mass_changes_by_the_integrated_flow():
    """n = 1: the air mass P V/(R T) of each chamber changes exactly by the integral of its mass flow."""
    m = make(**REF_KW, polytropic_index=1.0, integrator_max_substep_s=1e-4)
    dt = 1e-4
    s = m.true_state()
    mass0 = (s["air_mass_1_kg"], s["air_mass_2_kg"])
    flow_prev = m.mass_flows_kg_s()
    total = [0.0, 0.0]
    for k in range(5000):
        m.step(command_sequence(k * dt), dt)
        flow = m.mass_flows_kg_s()
        total[0] += 0.5 * (flow_prev[0] + flow[0]) * dt
        total[1] += 0.5 * (flow_prev[1] + flow[1]) * dt
        flow_prev = flow
    s = m.true_state()
    moved = s["air_mass_1_kg"] - mass0[0], s["air_mass_2_kg"] - mass0[1]
    assert abs(moved[0]) > 1e-4 and abs(moved[1]) > 1e-4
    assert moved[0] == pytest.approx(total[0], rel=2e-3)
    assert moved[1] == pytest.approx(total[1], rel=2e-3)


def test_homing_state_is_steady_under_the_homing_command():
    m = make(**QUIET)
    s0 = m.true_state()
    assert (s0["x_m"], s0["v_m_s"], s0["p1_pa"], s0["p2_pa"]) == (0.0, 0.0, PA, PS_ABS)
    assert s0["end_stop_contact"] == -1.0 and s0["force_n"] < -500.0  # pressed onto the stop
    for _ in range(1000):
        m.step(0.0, 1e-3)
    s = m.true_state()
    assert (s["x_m"], s["v_m_s"]) == (0.0, 0.0)
    assert s["p1_pa"] == pytest.approx(PA, abs=1e-6) and s["p2_pa"] == pytest.approx(PS_ABS, abs=1e-6)


@pytest.mark.parametrize("u, end", [(10.0, 1.0), (0.0, 0.0)])
def test_full_command_drives_to_an_end_stop_and_pins_there(u, end):
    m = make(**QUIET, initial_position_m=0.5, initial_valve_voltage_v=5.0,
             initial_pressure_1_gauge_pa=3e5, initial_pressure_2_gauge_pa=3.5e5)
    hit = None
    for k in range(4000):
        m.step(u, 1e-3)
        s = m.true_state()
        assert 0.0 <= s["x_m"] <= 1.0
        if hit is None and s["x_m"] == end:
            hit = k
    assert hit is not None and hit < 2500
    s = m.true_state()
    assert s["x_m"] == end and s["v_m_s"] == 0.0 and s["a_m_s2"] == 0.0
    p_supply, p_exhaust = (s["p1_pa"], s["p2_pa"]) if u > 5 else (s["p2_pa"], s["p1_pa"])
    assert p_supply > 0.999 * PS_ABS and p_exhaust < 1.01 * PA


def test_fuzz_never_nan_and_stays_physical():
    """Seeded random and extreme commands (incl. NaN, inf), odd tick lengths, from the homing state."""
    p = PneumaticCylinderParams.from_mapping(PRESETS.load("huang2008_rig"))
    m = PneumaticCylinderModel(p)
    rng = np.random.default_rng(2008)
    lo_p, hi_p = p.pressure_floor_pa, p.supply_pressure_pa
    seen = {"stop0": 0, "stop1": 0, "p_supply": 0, "p_atm": 0}
    u = 5.0
    for k in range(5000):
        if k % 250 == 0:
            mode = rng.integers(3)
            hold = rng.choice([0.0, 10.0, 1e9, -math.inf, 5.0])
        if mode == 0:
            u = hold
        elif rng.random() < 0.3:
            u = rng.choice([0.0, 10.0, 5.0, math.nan]) if rng.random() < 0.2 else rng.uniform(-2.0, 12.0)
        dt = 1e-3 if k % 97 else rng.choice([1e-4, 5e-3, 2e-2])
        m.step(u, dt)
        s = m.true_state()
        assert all(math.isfinite(v) for v in s.values()), s
        assert 0.0 <= s["x_m"] <= p.stroke_m
        assert lo_p <= s["p1_pa"] <= hi_p and lo_p <= s["p2_pa"] <= hi_p, s
        assert 0.0 <= s["command_V"] <= 10.0
        y = m.measure()
        assert np.all(np.isfinite(y))
        seen["stop0"] += s["x_m"] == 0.0
        seen["stop1"] += s["x_m"] == p.stroke_m
        seen["p_supply"] += max(s["p1_pa"], s["p2_pa"]) > 0.99 * hi_p
        seen["p_atm"] += min(s["p1_pa"], s["p2_pa"]) < 1.05 * PA
    assert min(seen.values()) > 50, seen  # the fuzz reached both stops, supply and atmosphere


def test_command_clamp_nan_and_dt_validation():
    m = make(**QUIET)
    m.step(55.0, 1e-3)
    assert m.true_state()["command_V"] == 10.0
    m.step(-3.0, 1e-3)
    assert m.true_state()["command_V"] == 0.0
    m.step(float("nan"), 1e-3)
    assert m.true_state()["command_V"] == m.safe_command == 5.0
    for bad in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="dt_s"):
            m.step(5.0, bad)


# ---------------------------------------------------------------- payload
def test_payload_fills_from_12_to_18_kg_at_half_a_kg_per_second():
    m = make(**QUIET)
    i = m.signal_names.index("payload_kg")
    samples = {}
    for k in range(16001):
        if k % 1000 == 0:
            samples[k // 1000] = (m.measure()[i], m.true_state()["moving_mass_kg"])
        m.step(0.0, 1e-3)
    assert samples[0][0] == 12.0
    assert samples[4][0] == pytest.approx(14.0, abs=1e-9)
    assert samples[12][0] == pytest.approx(18.0, abs=1e-9) and samples[16][0] == 18.0
    assert samples[16][1] == pytest.approx(18.0 + m.params.piston_rod_mass_kg)
    late = make(**QUIET, payload_fill_start_s=5.0).params
    assert late.payload_kg(4.9) == 12.0 and late.payload_kg(7.0) == pytest.approx(13.0)


def test_filling_tank_brakes_the_moving_carriage():
    """The inflowing water arrives at rest: M a = ... - M' v, so a filling tank decelerates a coasting piston."""
    kw = dict(QUIET, valve_underlap=0.0, initial_valve_voltage_v=5.0, initial_position_m=0.5,
              initial_pressure_1_gauge_pa=2.0e5, initial_pressure_2_gauge_pa=2.0e5 * 1.2566e-3 / 1.0556e-3,
              coulomb_friction_n=0.0, static_friction_n=0.0, viscous_friction_n_s_m=0.0)
    a, b = make(**kw, payload_fill_rate_kg_s=50.0), make(**kw, payload_fill_rate_kg_s=0.0)
    for m in (a, b):
        m._y[pc._V] = 0.1  # coasting at 0.1 m/s (test-only state injection)
    sa, sb = a.true_state(), b.true_state()
    mass = sa["moving_mass_kg"]
    assert sa["a_m_s2"] - sb["a_m_s2"] == pytest.approx(-50.0 * 0.1 / mass, rel=1e-9)


# ---------------------------------------------------------------- seal friction
def held_mid_stroke(net_force_n: float, **kw) -> PneumaticCylinderModel:
    """Critical centre, valve at its null, sealed chambers whose pressures give a net force."""
    p1g = 2.5e5
    p2g = (p1g * 1.2566e-3 - net_force_n) / 1.0556e-3
    return make(**QUIET, valve_underlap=0.0, initial_valve_voltage_v=5.0, initial_position_m=0.5,
                initial_pressure_1_gauge_pa=p1g, initial_pressure_2_gauge_pa=p2g, payload_fill_rate_kg_s=0.0, **kw)


def test_seal_sticks_below_breakaway_and_slides_above():
    """LuGre: a net force below F_s deflects the seal to F/sigma0 and the piston stops after a few
    tens of um (pre-sliding, partly plastic in LuGre); above F_s it breaks away and slides.
    (A tanh friction creeps at any force.)"""
    below = held_mid_stroke(30.0)
    assert below.true_state()["force_n"] == pytest.approx(30.0, rel=1e-9)
    for _ in range(2000):
        below.step(5.0, 1e-3)
    s = below.true_state()
    assert abs(s["v_m_s"]) < 1e-9 and s["friction_force_n"] == pytest.approx(s["force_n"], rel=1e-6)
    assert s["bristle_deflection_m"] == pytest.approx(s["friction_force_n"] / 1.5e6, rel=1e-6)
    assert 20e-6 < s["x_m"] - 0.5 < 100e-6  # measured 53 um: stuck
    above = held_mid_stroke(60.0)
    for _ in range(200):
        above.step(5.0, 1e-3)
    assert above.true_state()["x_m"] - 0.5 > 1e-3 and above.true_state()["v_m_s"] > 1e-3
    # the steady sliding force is the Stribeck curve plus viscous: F_c + sigma2 v well above v_s
    fast = make(**REF_KW)
    for _ in range(150):
        fast.step(7.5, 1e-3)
    s = fast.true_state()
    assert s["v_m_s"] > 10 * 0.02
    assert s["friction_force_n"] == pytest.approx(30.0 + 60.0 * s["v_m_s"], rel=2e-2)


def test_seal_deflection_is_held_at_an_end_stop():
    """At the stop the piston does not slide (v = 0): z keeps its impact value, the stop carries its force."""
    m = make(**QUIET, initial_position_m=0.9, initial_valve_voltage_v=5.0,
             initial_pressure_1_gauge_pa=3e5, initial_pressure_2_gauge_pa=3.5e5)
    for _ in range(1500):
        m.step(9.0, 1e-3)
    s = m.true_state()
    assert s["x_m"] == 1.0 and s["v_m_s"] == 0.0 and s["end_stop_contact"] == 1.0
    z_hit = s["bristle_deflection_m"]
    assert z_hit == pytest.approx(30.0 / 1.5e6, rel=0.2)  # arrived sliding: ~F_c/sigma0
    for _ in range(500):
        m.step(9.0, 1e-3)
        assert m.true_state()["bristle_deflection_m"] == z_hit
    assert m.true_state()["a_m_s2"] == 0.0 and m.true_state()["friction_force_n"] == pytest.approx(1.5e6 * z_hit)
    # released: the seal springs back (pre-sliding) and the piston leaves the stop
    for _ in range(300):
        m.step(1.0, 1e-3)
    s = m.true_state()
    assert s["x_m"] < 1.0 and s["bristle_deflection_m"] < 0.0


# ---------------------------------------------------------------- instruments
def test_truth_values_are_the_true_state_in_truth_names_order():
    m = make(**REF_KW)
    for k in range(300):
        m.step(command_sequence(k * 1e-3), 1e-3)
    truth = m.truth_values()
    assert truth.dtype == np.float64 and truth.shape == (len(m.truth_names),)
    assert m.truth_names[:len(m.signal_names)] == m.signal_names
    s = m.true_state()
    for name, value in zip(m.truth_names, truth):
        assert s[name] == value, name
    assert m.truth_values() is not m.truth_values()  # a fresh array


def test_encoder_quantises_and_velocity_is_the_count_difference():
    m = make(**dict(QUIET, position_resolution_m=5e-6), initial_position_m=0.5, initial_valve_voltage_v=5.6,
             initial_pressure_1_gauge_pa=3e5, initial_pressure_2_gauge_pa=3.5e5)
    prev = m.measure()[0]
    accels = []
    for _ in range(300):
        m.step(5.6, 1e-3)
        y = m.measure()
        assert y[0] / 5e-6 == pytest.approx(round(y[0] / 5e-6), abs=1e-6)
        assert abs(y[0] - m.true_state()["x_m"]) <= 2.5e-6 + 1e-12
        assert y[1] == pytest.approx((y[0] - prev) / 1e-3, abs=1e-9)
        accels.append((y[1], y[2]))
        prev = y[0]
    assert m.true_state()["v_m_s"] > 0.05
    # the acceleration record is the difference of that velocity
    for (v0, _), (v1, a1) in zip(accels, accels[1:]):
        assert a1 == pytest.approx((v1 - v0) / 1e-3, abs=1e-6)


def test_velocity_filter_is_a_first_order_low_pass_of_the_count_difference():
    kw = dict(QUIET, initial_position_m=0.5, initial_valve_voltage_v=5.6,
              initial_pressure_1_gauge_pa=3e5, initial_pressure_2_gauge_pa=3.5e5)
    raw, filt = make(**kw), make(**kw, velocity_filter_hz=50.0)
    alpha = 1.0 - math.exp(-2 * math.pi * 50.0 * 1e-3)
    raw.measure()
    filt.measure()
    y = 0.0
    for _ in range(200):
        raw.step(5.6, 1e-3)
        filt.step(5.6, 1e-3)
        y += alpha * (raw.measure()[1] - y)
        assert filt.measure()[1] == pytest.approx(y, rel=1e-12, abs=1e-15)


def test_measure_is_a_sample_and_seeded():
    """Every measure() is one DAQ tick (the difference channels advance); one seed, one sequence."""
    a, b, c = make(seed=7), make(seed=7), make(seed=8)
    seq = []
    for m in (a, b, c):
        out = []
        for k in range(200):
            out.append(m.measure())
            m.step(5.0 + 0.4 * math.sin(k * 1e-2), 1e-3)
        seq.append(np.array(out))
    np.testing.assert_array_equal(seq[0], seq[1])
    assert not np.array_equal(seq[0][:, 3], seq[2][:, 3])       # pressure noise differs by seed
    np.testing.assert_array_equal(seq[0][:, :3], seq[2][:, :3])  # x, v, a: encoder, no noise
    moving = make(**dict(REF_KW, position_resolution_m=5e-6))
    for _ in range(100):
        moving.measure()
        moving.step(7.0, 1e-3)
    first, second = moving.measure(), moving.measure()
    assert first[0] == second[0] and first[1] != 0.0 and second[1] == 0.0  # no motion between two samples
    q = make(seed=3, pressure_adc_bits=0)
    p1 = np.array([q.measure()[3] for _ in range(4000)])
    assert np.std(p1) == pytest.approx(300.0, rel=0.1) and np.mean(p1) == pytest.approx(PA, abs=20.0)
    lsb = 1e6 / 4096
    for v in make().measure()[3:5]:
        assert v / lsb == pytest.approx(round(v / lsb), abs=1e-9)
    m = make()
    m.measure()
    m.reset()  # re-seeded, filters back to "not yet sampled"
    np.testing.assert_array_equal(m.measure(), make().measure())


def test_instrument_figures_on_the_scenarios_move():
    """bench/state against bench/truth over huang2008-step's move (docs/plants/pneumatic_cylinder.md).

    Measured over [5 ms, 1.2 s] of the closed loop with fat-amssc: v error std 2.2 mm/s, 1.9 mm/s
    after its lag of 0.5 ms (the backward difference is the mean velocity over the last tick);
    a error std 3.3 m/s^2, lag 1.0 ms (the raw second difference of 5 um counts).
    """
    from eh_bench.bench.inprocess import simulate
    from eh_bench.bench.scenarios import load_scenario

    run = simulate(load_scenario("huang2008-step"), "fat-amssc", duration_s=1.2)
    t = run.t_s
    window = t >= 0.005

    def figures(name):
        meas = run.state[:, run.signal_names.index(name)]
        true = run.truth[:, run.truth_names.index(name)]
        stds = {tau: np.std((meas - np.interp(t - tau, t, true))[window]) for tau in np.arange(0.0, 2.05e-3, 1e-4)}
        lag = min(stds, key=stds.get)
        return np.std((meas - true)[window]), lag, stds[lag]

    v_std, v_lag, v_std_lagged = figures("v_m_s")
    assert 1.5e-3 < v_std < 3.0e-3 and 0.3e-3 <= v_lag <= 0.7e-3 and v_std_lagged < v_std
    a_std, a_lag, _ = figures("a_m_s2")
    assert 2.0 < a_std < 5.0 and 0.7e-3 <= a_lag <= 1.3e-3
    x_err = run.state[:, 0] - run.truth[:, 0]
    assert np.max(np.abs(x_err)) <= 2.5e-6 + 1e-12  # the encoder: half a count


# ---------------------------------------------------------------- interface, parameters
def test_interface_constants_and_reset():
    m = make()
    assert m.bench == "pneumatic_cylinder"
    assert m.signal_names == ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "payload_kg")
    assert m.truth_names == ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "payload_kg", "spool_opening",
                             "friction_force_n", "bristle_deflection_m")
    assert m.command_name == "valve_voltage_V" and m.command_limits == (0.0, 10.0) and m.safe_command == 5.0
    assert make(valve_null_voltage_v=5.2).safe_command == 5.2
    y = m.measure()
    assert y.dtype == np.float64 and y.shape == (6,)
    s0 = m.true_state()
    for _ in range(100):
        m.step(7.0, 1e-3)
    assert m.time_s == pytest.approx(0.1, abs=1e-15) and m.true_state()["x_m"] > 0.0
    assert m.true_state()["bristle_deflection_m"] != 0.0
    m.reset()
    assert m.time_s == 0.0 and m.true_state() == s0
    assert s0["bristle_deflection_m"] == 0.0 and s0["friction_force_n"] == 0.0  # seal relaxed at rest


def test_params_defaults_are_the_preset_and_roundtrip():
    p = PneumaticCylinderParams()
    assert (p.piston_area_1_m2, p.piston_area_2_m2, p.stroke_m) == (1.2566e-3, 1.0556e-3, 1.0)
    assert p.supply_pressure_pa == PS_ABS and p.valve_nominal_flow_l_min == 700.0
    # the defaults are the paper's and the catalogues' values; the rig differs where its docs say
    rig = PneumaticCylinderParams.from_mapping(PRESETS.load("huang2008_rig"))
    assert dataclasses.replace(rig, **{k: getattr(p, k) for k in plant_spec("pneumatic_cylinder").rig_differences}) == p
    assert PneumaticCylinderParams.from_mapping(p.to_mapping()) == p
    assert PneumaticCylinderParams.from_mapping({"stroke_m": 2}).stroke_m == 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.stroke_m = 1.0  # type: ignore[misc]


def test_preset_file_is_a_complete_ros_parameter_file():
    path = PRESETS.path("huang2008_rig")
    flat = yaml.safe_load(path.read_text())["/**/plant"]["ros__parameters"]
    fields = {f.name: f for f in dataclasses.fields(PneumaticCylinderParams)}
    assert set(flat) == set(fields) | {"preset", "bench"}
    hints = {"float": float, "int": int, "bool": bool}
    for key, value in flat.items():
        if key not in ("preset", "bench"):
            assert type(value) is hints[fields[key].type], (key, value)


def test_registry_builds_the_bench():
    model = make_plant("pneumatic_cylinder", PRESETS.load("huang2008_rig"))
    datasheet = PneumaticCylinderParams()
    differences = {k: getattr(datasheet, k) for k in plant_spec("pneumatic_cylinder").rig_differences}
    assert isinstance(model, PneumaticCylinderModel)
    assert dataclasses.replace(model.params, **differences) == datasheet


def test_benchmark_reports_its_figures(capsys):
    out = benchmark(seconds=0.05, repeats=1)
    assert set(out) >= {"step_us", "step_plus_measure_us", "step_at_end_stop_us", "real_time_factor",
                        "substeps_per_step", "first_step_s"}
    assert all(v > 0 and math.isfinite(v) for v in out.values())
    assert "pneumatic_cylinder" in capsys.readouterr().out
