"""Tests of the pump-controlled closed-circuit cylinder (Wang et al. 2022), eh_plant_sim.models.pump_cylinder."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from eh_plant_sim.presets import PRESETS
from eh_plant_sim.models import pump_cylinder as pc
from eh_plant_sim.models.friction import lugre_static_force
from eh_plant_sim.models.pump_cylinder import RPM_TO_RAD_S, PumpCylinderModel, PumpCylinderParams, dead_zone_rpm
from eh_plant_sim.registry import make_plant, plant_spec

from model_runs import held_input_reference, stepped_model

QUIET = dict(
    position_noise_std_m=0.0,
    pressure_noise_std_pa=0.0,
    motor_speed_noise_std_rad_s=0.0,
)
#: no seal friction: the viscous B_c alone, as the model was before LuGre
NO_FRICTION = dict(coulomb_friction_n=0.0, static_friction_n=0.0, bristle_damping_n_s_m=0.0)
STATE = ("x_m", "v_m_s", "pa_pa", "pb_pa", "motor_speed_rad_s", "bristle_deflection_m")


def make(**kw) -> PumpCylinderModel:
    return PumpCylinderModel(PumpCylinderParams(**kw))


# ---------------------------------------------------------------- reference ODE
def reference_rhs(p: PumpCylinderParams):
    """Independent restatement of the model ODE (6 states incl. motor and bristle) for solve_ivp.

    Eqs (2)-(5) with chamber volumes V0 +- A x, leakage split, smooth make-up and relief
    valves, first-order motor lag towards the dead-zone output, LuGre seal friction
    (Canudas de Wit et al. 1995) and the roll-gap load d(t) = d + F_ecc sin(2 pi f t + phi)
    + F_h, F_h given per tick. Valid off the end stops and the hard pressure limits.
    """
    A = p.piston_area_m2
    dp = p.pump_displacement_m3_rev / (2 * math.pi)
    ci = p.pump_internal_leakage_m3_s_pa + p.cylinder_internal_leakage_m3_s_pa
    ce = p.pump_external_leakage_m3_s_pa + p.cylinder_external_leakage_m3_s_pa
    pacc = p.accumulator_pressure_pa
    p_mk = pacc - p.check_valve_cracking_pa
    p_rv = p.relief_pressure_pa - p.relief_override_pa
    g_r = p.relief_rated_flow_m3_s / p.relief_override_pa
    g_m = p.check_valve_conductance_m3_s_pa
    dl = p.valve_smoothing_pa
    fc, fs, vs = p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s
    s0, s1, s2 = p.bristle_stiffness_n_m, p.bristle_damping_n_s_m, p.viscous_damping_n_s_m

    def ramp(y):
        return 0.0 if y <= 0 else (y * y / (2 * dl) if y < dl else y - dl / 2)

    def f(t, y, w_set, f_h):
        x, v, pa, pb, w, z = y
        if fs > 0.0:
            g = fc + (fs - fc) * math.exp(-((v / vs) ** 2))
            dz = v - s0 * abs(v) * z / g
        else:
            dz = 0.0
        friction = s0 * z + s1 * dz + s2 * v
        load = p.load_force_n + p.roll_eccentricity_force_n * math.sin(
            2 * math.pi * p.roll_speed_hz * t + p.roll_eccentricity_phase_rad) + f_h
        a = (A * (pa - pb) - p.spring_stiffness_n_m * x - load - friction) / p.mass_kg
        qa = g_m * ramp(p_mk - pa) - g_r * ramp(pa - p_rv)
        qb = g_m * ramp(p_mk - pb) - g_r * ramp(pb - p_rv)
        q = dp * w - A * v - ci * (pa - pb)
        return [
            v,
            a,
            p.bulk_modulus_pa / (p.chamber_volume_a_m3 + A * x) * (q - ce * (pa - pacc) + qa),
            p.bulk_modulus_pa / (p.chamber_volume_b_m3 - A * x) * (-q - ce * (pb - pacc) + qb),
            (w_set - w) / p.motor_time_constant_s,
            dz,
        ]

    return f


ATOL = [1e-14, 1e-12, 1e-4, 1e-4, 1e-10, 1e-15]


def command_sequence(t: float) -> float:
    """Around the holding command: a sine plus a square wave through the dead-zone (down to -0.9 V)."""
    return 1.8 + 1.2 * math.sin(2 * math.pi * 0.8 * t) + (1.5 if (t % 0.6) < 0.3 else -1.5)


#: the holding command of the preset (238 r/min through the dead-zone), ~1.773 V
HOLDING_V = 1.7734862616952944


def slow_reversals(t: float) -> float:
    """About the holding command, 0.8 V at 0.8 Hz: the piston swings +-30 um and reverses slowly,
    the seal sliding at up to ~F_s each way and going through pre-sliding at every reversal."""
    return HOLDING_V + 0.8 * math.sin(2 * math.pi * 0.8 * t)


def run_pair(p: PumpCylinderParams, dt: float, n: int, command=command_sequence):
    """(reference, model) trajectories of STATE after each of n ticks of dt."""
    model = PumpCylinderModel(p)
    f = reference_rhs(p)
    s = model.true_state()
    y = [s[k] for k in STATE]
    ref, got = [], []
    for k in range(n):
        u = command(k * dt)
        f_h = model.true_state()["thickness_force_n"]  # held over this tick
        sol = solve_ivp(f, (k * dt, (k + 1) * dt), y, method="LSODA", rtol=1e-11, atol=ATOL,
                        args=(model.speed_setpoint_rad_s(u), f_h))
        assert sol.success
        y = sol.y[:, -1].tolist()
        ref.append(y)
        model.step(u, dt)
        s = model.true_state()
        got.append([s[k] for k in STATE])
    return np.array(ref), np.array(got)


@pytest.fixture(scope="module")
def reference_1ms():
    p = PumpCylinderParams(**QUIET)
    f = reference_rhs(p)
    model = PumpCylinderModel(p)
    s = model.true_state()
    y = [s[k] for k in STATE]
    return held_input_reference(f, y, 1e-3, 1000, lambda t: (model.speed_setpoint_rad_s(command_sequence(t)), 0.0),
                                rtol=1e-11, atol=ATOL)


def _run_model(p: PumpCylinderParams, dt: float, n: int) -> np.ndarray:
    return stepped_model(PumpCylinderModel(p), dt, n, command_sequence, STATE)


def test_default_substeps_match_tight_reference_well_below_sensor_resolution(reference_1ms):
    p = PumpCylinderParams(**QUIET)
    ref = reference_1ms
    # the test run moves, crosses the dead-zone and opens a make-up check valve
    assert np.ptp(ref[:, 0]) > 5e-5 and ref[:, 4].min() < 0.0 < ref[:, 4].max()
    assert ref[:, 3].min() < p.accumulator_pressure_pa - p.check_valve_cracking_pa
    # ... and the seal slides both ways (|F_f| up to ~F_s), its bristles reversing
    assert ref[:, 5].min() < -0.5 * p.coulomb_friction_n / p.bristle_stiffness_n_m
    assert ref[:, 5].max() > 0.5 * p.coulomb_friction_n / p.bristle_stiffness_n_m
    got = _run_model(p, 1e-3, len(ref))
    # 1 ms ticks, 9 RK4 sub-steps: < 1 nm (resolution 100 nm), < 100 Pa (LSB 381 Pa)
    assert np.max(np.abs(got[:, 0] - ref[:, 0])) < 1e-9
    assert np.max(np.abs(got[:, 2:4] - ref[:, 2:4])) < 100.0
    assert np.max(np.abs(got[:, 4] - ref[:, 4])) < 1e-7  # motor lag: exact (the reference is at 1e-11 rtol)
    assert np.max(np.abs(got[:, 5] - ref[:, 5])) < 1e-9  # bristle deflection (F_c/sigma0 = 15 um)


def test_slow_reversals_through_pre_sliding_match_the_reference():
    """Stick-slip territory: at each slow reversal the seal passes from sliding one way, through
    its elastic pre-sliding range (|z| < F_s/sigma0 = 22 um), to sliding the other way."""
    p = PumpCylinderParams(**QUIET)
    ref, got = run_pair(p, 1e-3, 1600, slow_reversals)
    v = ref[:, 1]
    friction_range = p.bristle_stiffness_n_m * ref[:, 5]
    assert np.count_nonzero(np.diff(np.sign(v)) != 0) >= 2  # two reversals
    assert friction_range.max() > 1.1 * p.coulomb_friction_n and friction_range.min() < -1.1 * p.coulomb_friction_n
    assert np.max(np.abs(got[:, 0] - ref[:, 0])) < 1e-9
    assert np.max(np.abs(got[:, 1] - ref[:, 1])) < 1e-8
    assert np.max(np.abs(got[:, 2:4] - ref[:, 2:4])) < 100.0
    assert np.max(np.abs(got[:, 5] - ref[:, 5])) < 1e-9  # bristle deflection


def test_rolling_force_disturbance_matches_the_reference():
    """The eccentricity sine at the RK4 stage times, the entry-thickness force held over each tick."""
    mapping = dict(PRESETS.load("wang2022_rolling"), **QUIET)
    # a faster, larger eccentricity than the preset's, so that its change within a tick counts
    p = PumpCylinderParams.from_mapping({**mapping, "roll_eccentricity_force_n": 2.0e4, "roll_speed_hz": 7.0,
                                         "roll_eccentricity_phase_rad": 0.3})
    ref, got = run_pair(p, 1e-3, 600, slow_reversals)
    # 3 nm: 3 % of the sensor's 100 nm count, under a 20 kN, 7 Hz force (the held F_h kicks the
    # hydraulic mode a little at each tick)
    assert np.max(np.abs(got[:, 0] - ref[:, 0])) < 3e-9
    assert np.max(np.abs(got[:, 2:4] - ref[:, 2:4])) < 100.0
    assert np.max(np.abs(got[:, 5] - ref[:, 5])) < 3e-9  # bristle deflection


def test_integrator_converges_with_smaller_substeps(reference_1ms):
    p = PumpCylinderParams(**QUIET, integrator_max_substep_s=2.5e-5)  # 40 sub-steps per tick
    got = _run_model(p, 1e-3, len(reference_1ms))
    assert np.max(np.abs(got[:, 0] - reference_1ms[:, 0])) < 2e-11
    assert np.max(np.abs(got[:, 2:4] - reference_1ms[:, 2:4])) < 1.0
    assert np.max(np.abs(got[:, 5] - reference_1ms[:, 5])) < 2e-11


def test_long_ticks_take_more_substeps_and_stay_accurate():
    """10 ms ticks: the stiffness bound picks ~86 sub-steps; start off mid-stroke."""
    p = PumpCylinderParams(**QUIET, initial_position_m=-3e-4)
    ref, got = run_pair(p, 1e-2, 60)
    assert np.max(np.abs(got[:, 0] - ref[:, 0])) < 1e-9
    assert np.max(np.abs(got[:, 2:4] - ref[:, 2:4])) < 100.0
    m = PumpCylinderModel(p)
    m.step(1.0, 1e-2)
    assert m.true_state()["substeps_last_step"] >= 1e-2 * p.hydraulic_natural_frequency_rad_s(-3e-4)


def test_a_single_explicit_step_per_tick_is_unstable(monkeypatch):
    """Why the sub-steps: one RK4 step of 1 ms (h w_h ~ 8.6, beyond RK4's 2.83) blows up."""
    monkeypatch.setattr(pc, "STIFFNESS_STEP_FACTOR", 1e9)
    # no seal: the friction's own bound would add sub-steps once the velocity blows up
    p = PumpCylinderParams(**QUIET, **NO_FRICTION, integrator_max_substep_s=1e-3, relief_pressure_pa=1e9,
                           relief_override_pa=1e8)
    m = PumpCylinderModel(p)
    for k in range(60):
        m.step(command_sequence(k * 1e-3), 1e-3)
    s = m.true_state()
    assert s["substeps_last_step"] == 1.0
    # the chamber pressures have left any physical range (pinned at the hard limits or beyond)
    assert max(abs(s["pa_pa"] - 8.5e5), abs(s["pb_pa"] - 5e5)) > 1e7


def test_hydraulic_natural_frequency_of_the_free_response():
    """Pressure kick at rest, no valves or leakage in play: the pressure oscillates at w_h (~8.56e3 rad/s)."""
    p = PumpCylinderParams(**QUIET, **NO_FRICTION, pump_internal_leakage_m3_s_pa=0.0,
                           pump_external_leakage_m3_s_pa=0.0, cylinder_internal_leakage_m3_s_pa=0.0,
                           initial_equilibrium=False,
                           initial_pressure_a_pa=2e6, initial_pressure_b_pa=1e6, load_force_n=0.0)
    m = PumpCylinderModel(p)
    dt = 2e-6
    pa = []
    for _ in range(4000):
        m.step(0.0, dt)
        pa.append(m.true_state()["pa_pa"])
    pa = np.array(pa) - np.mean(pa)
    crossings = np.flatnonzero((pa[:-1] < 0) & (pa[1:] >= 0))
    period = np.mean(np.diff(crossings)) * dt
    wh = p.hydraulic_natural_frequency_rad_s(0.0)
    assert 8.4e3 < wh < 8.7e3  # the paper's 4 be A^2/(Vt m) + K/m with Table 1
    assert 2 * math.pi / period == pytest.approx(wh, rel=0.01)


# --------------------------------------------------------------- components
def test_dead_zone_eq_39_and_motor_lag_exact():
    p = PumpCylinderParams(**QUIET)
    m = PumpCylinderModel(p)
    for v in (0.0, 0.02792, -0.04731, 0.027, -0.047):
        assert m.speed_setpoint_rad_s(v) == 0.0
    assert m.speed_setpoint_rad_s(1.02792) == pytest.approx(0.1364 * 1000.0 * RPM_TO_RAD_S, rel=1e-12)
    assert m.speed_setpoint_rad_s(-1.04731) == pytest.approx(-0.142 * 1000.0 * RPM_TO_RAD_S, rel=1e-12)
    assert dead_zone_rpm(5000.0, 27.92, -47.31, 0.1364, 0.142) == pytest.approx(0.1364 * (5000 - 27.92))
    # set-point saturation
    fast = PumpCylinderModel(PumpCylinderParams(**QUIET, motor_max_speed_rpm=500.0))
    assert fast.speed_setpoint_rad_s(10.0) == pytest.approx(500.0 * RPM_TO_RAD_S)
    # first-order speed loop, exact over any tick length
    w0 = m.true_state()["motor_speed_rad_s"]
    w_set = m.speed_setpoint_rad_s(5.0)
    m.step(5.0, 2e-3)
    expected = w_set + (w0 - w_set) * math.exp(-2e-3 / p.motor_time_constant_s)
    assert m.true_state()["motor_speed_rad_s"] == pytest.approx(expected, rel=1e-13)


def test_initial_state_holds_the_load_and_steady_speed_matches_leakage():
    """Start at rest holding d: pA - pB = d/A, motor at Dp w = Ct (pA - pB) (eq. 4 at rest)."""
    p = PumpCylinderParams(**QUIET, pump_external_leakage_m3_s_pa=0.0, cylinder_external_leakage_m3_s_pa=0.0,
                           pump_internal_leakage_m3_s_pa=9e-11, cylinder_internal_leakage_m3_s_pa=0.0)
    m = PumpCylinderModel(p)
    s = m.true_state()
    assert s["load_pressure_pa"] * p.piston_area_m2 == pytest.approx(p.load_force_n, rel=1e-12)
    assert s["pump_flow_m3_s"] == pytest.approx(p.total_leakage_m3_s_pa() * s["load_pressure_pa"], rel=1e-12)
    assert s["a_m_s2"] == pytest.approx(0.0, abs=1e-9)
    # the seal starts relaxed: it carries nothing, the pressures hold the whole load
    assert s["bristle_deflection_m"] == 0.0 and s["friction_force_n"] == 0.0
    # hold the motor at that speed (a command whose dead-zone output is the holding speed)
    n_hold = s["motor_speed_rad_s"] / RPM_TO_RAD_S
    u = (n_hold / p.deadzone_right_slope_rpm_mv + p.deadzone_right_break_mv) / 1000.0
    for _ in range(2000):
        m.step(u, 1e-3)
    s2 = m.true_state()
    assert abs(s2["x_m"]) < 1e-11 and abs(s2["v_m_s"]) < 1e-10
    assert s2["pa_pa"] == pytest.approx(s["pa_pa"], abs=1e-3) and s2["pb_pa"] == pytest.approx(s["pb_pa"], abs=1e-3)


def test_external_leakage_is_made_up_by_the_check_valve():
    """With external leakage the mean pressure drains until the low side's check valve feeds it."""
    p = PumpCylinderParams(**QUIET)
    m = PumpCylinderModel(p)
    u = (m.true_state()["motor_speed_rad_s"] / RPM_TO_RAD_S / p.deadzone_right_slope_rpm_mv
         + p.deadzone_right_break_mv) / 1000.0
    for _ in range(8000):
        m.step(u, 1e-3)
    s = m.true_state()
    p_mk = p.accumulator_pressure_pa - p.check_valve_cracking_pa
    assert s["pb_pa"] < p_mk and s["makeup_b_m3_s"] > 0.0 and s["makeup_a_m3_s"] == 0.0
    assert abs(s["v_m_s"]) < 1e-7  # (nearly) settled at a new equilibrium
    # at rest the make-up flow replaces what leaks out of both chambers to the drain (eqs 2-3 summed)
    ce = p.external_leakage_m3_s_pa
    drain = ce * (s["pa_pa"] - p.accumulator_pressure_pa) + ce * (s["pb_pa"] - p.accumulator_pressure_pa)
    assert s["makeup_b_m3_s"] == pytest.approx(drain, rel=0.02)


@pytest.mark.parametrize("friction", ["lugre", "viscous only"])
def test_steady_velocity_is_pump_flow_minus_leakage_over_area(friction):
    """No spring, no load: A v = Dp w - Ct (pA - pB), (pA - pB) A = F_f(v), the seal's steady
    sliding force: the Stribeck curve g(v) plus sigma2 v (B_c v alone without dry friction)."""
    p = PumpCylinderParams(**QUIET, **(NO_FRICTION if friction == "viscous only" else {}), spring_stiffness_n_m=0.0,
                           load_force_n=0.0, initial_position_m=-2.5e-3, pump_external_leakage_m3_s_pa=0.0)
    m = PumpCylinderModel(p)
    for _ in range(600):
        m.step(6.0, 1e-3)  # ~1.9 v_s: sliding well past the Stribeck dip
    s = m.true_state()
    w = m.speed_setpoint_rad_s(6.0)
    A = p.piston_area_m2
    dp = p.pump_displacement_m3_rev / (2 * math.pi)
    ct = p.internal_leakage_m3_s_pa
    v = s["v_m_s"]
    f = lugre_static_force(v, p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s,
                           p.viscous_damping_n_s_m)
    assert s["motor_speed_rad_s"] == pytest.approx(w, rel=1e-9)
    assert A * v == pytest.approx(dp * w - ct * f / A, rel=1e-9)
    assert s["friction_force_n"] == pytest.approx(f, rel=1e-9)
    assert s["load_pressure_pa"] * A == pytest.approx(f, rel=1e-9)
    if friction == "lugre":  # steady sliding: dz/dt = 0, the bristles at g(v)/sigma0
        assert 1.5 * p.stribeck_velocity_m_s < v < 2.5 * p.stribeck_velocity_m_s
        g = f - p.viscous_damping_n_s_m * v
        assert p.coulomb_friction_n < g < 1.05 * p.coulomb_friction_n
        assert s["bristle_deflection_m"] * p.bristle_stiffness_n_m == pytest.approx(g, rel=1e-9)


def test_acceleration_and_friction_are_the_force_balance():
    """True a is dv/dt; the truth's friction force, load and z are the ones in eq. (5)."""
    m = make(**QUIET)
    for k in range(300):
        m.step(command_sequence(k * 1e-3), 1e-3)
    s0 = m.true_state()
    m.step(command_sequence(0.3), 1e-7)
    s1 = m.true_state()
    assert s0["a_m_s2"] == pytest.approx((s1["v_m_s"] - s0["v_m_s"]) / 1e-7, rel=1e-3, abs=1e-5)
    p = m.params
    net = (p.piston_area_m2 * s1["load_pressure_pa"] - p.spring_stiffness_n_m * s1["x_m"] - s1["load_force_n"]
           - s1["friction_force_n"])
    assert s1["a_m_s2"] == pytest.approx(net / p.mass_kg, rel=1e-9, abs=1e-9)
    dz = (s1["bristle_deflection_m"] - s0["bristle_deflection_m"]) / 1e-7
    f = p.bristle_stiffness_n_m * s1["bristle_deflection_m"] + p.bristle_damping_n_s_m * dz \
        + p.viscous_damping_n_s_m * s1["v_m_s"]
    assert s1["friction_force_n"] == pytest.approx(f, rel=1e-3)
    truth = m.truth_values()
    assert m.truth_names == tuple(s1)[1:10] and truth.dtype == np.float64
    assert truth.tolist() == [s1[name] for name in m.truth_names]
    assert m.truth_values() is not truth  # a fresh array


# --------------------------------------------------------------- invariants
#: Table 1's leakage (Ct = 9e-11) caps the load pressure the pump can hold at ~2 MPa, so the
#: preset never opens its relief valves; a tight variant (leakage / 20) reaches them.
TIGHT = dict(pump_internal_leakage_m3_s_pa=3.5e-12, pump_external_leakage_m3_s_pa=5e-13,
             cylinder_internal_leakage_m3_s_pa=7.5e-13)


@pytest.mark.parametrize("variant, reached", [("preset", ("makeup",)), ("tight", ("stop", "relief", "makeup"))])
def test_fuzz_stays_physical(variant, reached):
    mapping = dict(PRESETS.load("wang2022_rig"))
    if variant == "tight":
        mapping.update(TIGHT)
    p = PumpCylinderParams.from_mapping(mapping)
    m = PumpCylinderModel(p)
    rng = np.random.default_rng(20220823)
    xmax = p.stroke_m / 2
    stats = {"stop": 0, "relief": 0, "makeup": 0}
    u = 0.0
    mode = 0
    hold = 0.0
    for k in range(10000):
        if k % 2500 == 0:  # segments: long extreme holds (end stops, relief) or random chatter
            mode = int(rng.integers(3))
            hold = float(rng.choice([-10.0, 10.0, 1e9, -math.inf]))
        if mode == 0:
            u = hold
        elif rng.random() < 0.3:
            u = float(rng.choice([-10.0, 10.0, 0.0, math.nan])) if rng.random() < 0.2 else rng.uniform(-12.0, 12.0)
        dt = 1e-3 if k % 97 else float(rng.choice([1e-4, 5e-3, 2e-2]))
        m.step(u, dt)
        s = m.true_state()
        assert all(math.isfinite(v) for v in s.values()), s
        assert -xmax <= s["x_m"] <= xmax
        assert 0.0 <= p.cavitation_pressure_pa <= s["pa_pa"] <= p.relief_pressure_pa, s
        assert 0.0 <= p.cavitation_pressure_pa <= s["pb_pa"] <= p.relief_pressure_pa, s
        assert -10.0 <= s["command_V"] <= 10.0
        # LuGre keeps |z| <= F_s/sigma0 (the stops hold it where it was)
        assert abs(s["bristle_deflection_m"]) <= 1.001 * p.static_friction_n / p.bristle_stiffness_n_m
        assert np.all(np.isfinite(m.measure()))
        stats["stop"] += s["end_stop_contact"] != 0.0
        stats["relief"] += (s["relief_a_m3_s"] + s["relief_b_m3_s"]) > 0.0
        stats["makeup"] += (s["makeup_a_m3_s"] + s["makeup_b_m3_s"]) > 0.0
    assert min(stats[k] for k in reached) > 50, stats  # the fuzz did reach them


def test_table_1_leakage_caps_the_load_pressure():
    """Full pump flow against the leakage: pA - pB <= Dp w_max / C_i, ~2 MPa with Table 1 (no relief)."""
    p = PumpCylinderParams(**QUIET)
    m = PumpCylinderModel(p)
    for _ in range(1000):
        m.step(10.0, 1e-2)
    s = m.true_state()
    assert s["end_stop_contact"] == 0.0 and abs(s["v_m_s"]) < 1e-5  # nearly stalled (free speed 1.6e-3)
    # chamber A at rest: the pump's flow all leaks, internally across the load and externally
    leak = (p.internal_leakage_m3_s_pa * s["load_pressure_pa"]
            + p.external_leakage_m3_s_pa * (s["pa_pa"] - p.accumulator_pressure_pa))
    assert s["pump_flow_m3_s"] == pytest.approx(leak + p.piston_area_m2 * s["v_m_s"], rel=1e-3)
    assert s["load_pressure_pa"] < 2.5e6 and s["relief_a_m3_s"] == 0.0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_end_stop_pins_piston_and_relief_limits_pressure(sign):
    p = PumpCylinderParams(**QUIET, **TIGHT)
    m = PumpCylinderModel(p)
    held = []
    for _ in range(3000):
        m.step(sign * 10.0, 1e-3)
        s = m.true_state()
        assert abs(s["x_m"]) <= p.stroke_m / 2
        if s["end_stop_contact"] != 0.0:
            held.append((s["bristle_deflection_m"], s["friction_force_n"]))
    s = m.true_state()
    assert s["end_stop_contact"] == sign and s["x_m"] == sign * p.stroke_m / 2 and s["v_m_s"] == 0.0
    # held at the stop, the seal does not slide: z keeps the deflection it had on arrival (sliding
    # outwards, ~F_c/sigma0) and its force is sigma0 z alone
    assert len(held) > 100 and len({z for z, _ in held[5:]}) == 1
    z = held[-1][0]
    assert sign * z == pytest.approx(p.coulomb_friction_n / p.bristle_stiffness_n_m, rel=0.2)
    assert s["friction_force_n"] == p.bristle_stiffness_n_m * z
    high = s["pa_pa"] if sign > 0 else s["pb_pa"]
    # the pump's flow less the leakage goes over the relief valve, between cracking and full-flow pressure
    assert p.relief_pressure_pa - p.relief_override_pa < high <= p.relief_pressure_pa
    low = s["pb_pa"] if sign > 0 else s["pa_pa"]
    relief = s["relief_a_m3_s"] if sign > 0 else s["relief_b_m3_s"]
    leak = p.internal_leakage_m3_s_pa * (high - low) + p.external_leakage_m3_s_pa * (high - p.accumulator_pressure_pa)
    assert relief == pytest.approx(abs(s["pump_flow_m3_s"]) - leak, rel=1e-3)


def test_command_clamp_nan_and_dt_validation():
    m = make(**QUIET)
    m.step(55.0, 1e-3)
    assert m.true_state()["command_V"] == 10.0
    m.step(float("nan"), 1e-3)
    s = m.true_state()
    assert s["command_V"] == m.safe_command and s["motor_setpoint_rad_s"] == 0.0  # motor stopped
    for bad in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="dt_s"):
            m.step(0.0, bad)


# --------------------------------------------------------------- interface
def test_interface_constants_sensors_and_reset():
    p = PumpCylinderParams()
    m = PumpCylinderModel(p)
    assert m.bench == "pump_cylinder"
    assert m.signal_names == ("x_m", "v_m_s", "a_m_s2", "pa_pa", "pb_pa", "motor_speed_rad_s")
    assert m.truth_names == m.signal_names + ("load_force_n", "friction_force_n", "bristle_deflection_m")
    assert m.command_name == "motor_command_V" and m.command_limits == (-10.0, 10.0) and m.safe_command == 0.0
    assert pc.DAQ_SAMPLE_PERIOD_S == 1e-3  # the bench's tick: the DAQ samples once per tick
    ys = []
    for k in range(200):
        y = m.measure()
        assert y.dtype == np.float64 and y.shape == (6,)
        ys.append(y)
        m.step(command_sequence(k * 1e-3), 1e-3)
    ys = np.array(ys)
    # sub-micrometre position sensor: multiples of the resolution
    q = ys[:, 0] / p.position_resolution_m
    assert np.allclose(q, np.round(q), atol=1e-6)
    # pressures through a 16-bit converter
    lsb = p.pressure_full_scale_pa / 2**16
    assert np.allclose(ys[:, 3] / lsb, np.round(ys[:, 3] / lsb), atol=1e-6)
    # v and a: the DAQ's observer of the position channel, not the true values plus noise
    channels = {d.name: d for d in m.instruments.derived}
    assert {(n, d.source, d.method, d.order, d.bandwidth_hz) for n, d in channels.items()} == {
        ("v_m_s", "x_m", "observer", 1, 60.0), ("a_m_s2", "x_m", "observer", 2, 60.0)}
    assert ys[0, 1] == 0.0 and ys[0, 2] == 0.0  # settled on the first sample, at rest
    m.reset()
    again = np.array([m.measure() for _ in range(1)])
    assert np.array_equal(again[0], ys[0])  # same seed, same first sample
    assert m.time_s == 0.0


def test_measure_is_one_sample_of_the_daq():
    """Every call advances the DAQ by a tick: two calls without a step give two samples."""
    a, b = make(), make()
    first = [a.measure_values(), a.measure_values()]
    assert first[0] == b.measure_values() and first[1] == b.measure().tolist()
    assert first[0][0] != first[1][0] or first[0][3] != first[1][3]  # new noise


# ------------------------------------------------------------ instruments
def _s_curve_run(seconds: float, **overrides):
    """The first 0.1 mm step of wang2022-s-curve under the PID of the scenario (readings, truth)."""
    from eh_bench.bench.parameter_files import plant_model_parameters, reference_parameters
    from eh_bench.bench.scenarios import load_scenario
    from eh_controllers.registry import make_law
    from eh_controllers.trajectories import trajectory_from_mapping

    scenario = load_scenario("wang2022-s-curve")
    plant = make_plant(scenario.bench, {**plant_model_parameters(scenario, scenario.seed), **overrides})
    law = make_law("pid", {}, bench=scenario.bench)
    trajectory = trajectory_from_mapping(reference_parameters(scenario))
    n = round(seconds / 1e-3)
    readings, truth = np.empty((n, 6)), np.empty((n, 9))
    for k in range(n):
        y = plant.measure_values()
        readings[k], truth[k] = y, plant.truth_values()
        u = law.update(k * 1e-3, dict(zip(plant.signal_names, y)), trajectory.evaluate(k * 1e-3), 1e-3)
        plant.step(min(max(u, -10.0), 10.0), 1e-3)
    return readings, truth


def test_observer_gives_the_v_and_a_the_docs_state():
    """docs/plants/pump_cylinder.md, 'Instruments': on the s-curve (PID), 60 Hz observer.

    Measured: v error std 1.6e-5 m/s and a error std 2.2e-3 m/s^2, hold and move alike:
    the sensor's noise and counts through the observer. A differenced 0.1 um sensor:
    8.1e-5 m/s, 0.14 m/s^2.
    """
    readings, truth = _s_curve_run(7.0)
    t = np.arange(len(truth)) * 1e-3
    hold, move = (t > 2.0) & (t < 5.0), (t >= 5.0) & (t < 6.0)
    ev, ea = readings[:, 1] - truth[:, 1], readings[:, 2] - truth[:, 2]
    assert 1.0e-5 < np.std(ev[hold]) < 2.5e-5 and 1.0e-5 < np.std(ev[move]) < 2.5e-5
    assert 1.5e-3 < np.std(ea[hold]) < 3.0e-3 and 1.5e-3 < np.std(ea[move]) < 3.0e-3
    # the observed v follows the move without lag (best-fit delay 0-5 ms)
    err = [np.sqrt(np.mean((readings[d:, 1] - truth[:len(truth) - d, 1])[move[d:]] ** 2)) for d in range(20)]
    assert int(np.argmin(err)) <= 5
    # the position channel: noise 5e-8 and 0.1 um counts, ~5.8e-8 m
    assert 4.5e-8 < np.std(readings[:, 0] - truth[:, 0]) < 7.0e-8
    # a differenced position, for comparison: ~5x the observer's v noise
    vd = np.diff(readings[:, 0]) / 1e-3
    assert 6e-5 < np.std((vd - truth[1:, 1])[hold[1:]]) < 1.0e-4


def test_observer_lag_on_the_ideal_s_curve():
    """The observer alone fed the exact 0.1 mm s-curve (the scenario's fifth-order move over 1 s):
    v within 0.1 % of its peak and no lag, a 8 % of its peak off and ~7 ms behind."""
    m = make(**QUIET, position_resolution_m=0.0)
    tau = np.clip((np.arange(1500) * 1e-3 - 0.1) / 1.0, 0.0, 1.0)
    ref = 1e-4 * np.column_stack([10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4,
                                  60 * tau - 180 * tau**2 + 120 * tau**3])
    truth = np.zeros(9)
    out = []
    for row in ref:
        truth[:3] = row
        out.append(m.instruments.sample(truth))
    out = np.array(out)
    assert np.max(np.abs(out[:, 1] - ref[:, 1])) < 0.002 * np.max(ref[:, 1])
    assert 0.04 < np.max(np.abs(out[:, 2] - ref[:, 2])) / np.max(ref[:, 2]) < 0.12
    lag = min(range(60), key=lambda d: np.max(np.abs(out[d:, 2] - ref[:1500 - d, 2])))
    assert 4 <= lag <= 10


# ------------------------------------------------------------ seal friction
def test_seal_friction_breaks_away_at_the_static_force():
    """From rest, the pump pushes the free piston at a constant slow speed (v = 0.06 v_s): the
    seal first deflects elastically (pre-sliding: z = x), then its force saturates at g(v) ~ F_s."""
    p = PumpCylinderParams(**QUIET, spring_stiffness_n_m=0.0, load_force_n=0.0, initial_equilibrium=False,
                           initial_pressure_a_pa=5e5, initial_pressure_b_pa=5e5,
                           pump_internal_leakage_m3_s_pa=0.0, pump_external_leakage_m3_s_pa=0.0,
                           cylinder_internal_leakage_m3_s_pa=0.0)
    m = PumpCylinderModel(p)
    rows = []
    for _ in range(5000):
        m.step(0.2, 1e-3)  # 23.5 r/min: v = Dp w / A = 2.8e-5 m/s
        s = m.true_state()
        rows.append((s["x_m"], s["v_m_s"], s["bristle_deflection_m"], s["friction_force_n"]))
    x, v, z, friction = np.array(rows).T
    assert np.all(v[50:] > 0.0) and np.max(v[50:]) < 0.1 * p.stribeck_velocity_m_s
    # pre-sliding: the piston moves by deflecting the seal, dz/dx = 1 - sigma0 z / g, so
    # z = (g/sigma0)(1 - exp(-sigma0 x / g)): elastic (z = x) at first, saturating at g/sigma0
    g = p.coulomb_friction_n + (p.static_friction_n - p.coulomb_friction_n) * math.exp(
        -((v[-1] / p.stribeck_velocity_m_s) ** 2))
    presliding = friction < 0.8 * p.static_friction_n
    assert np.count_nonzero(presliding) > 100
    expected = g / p.bristle_stiffness_n_m * (1.0 - np.exp(-p.bristle_stiffness_n_m * x / g))
    assert np.all(np.abs(z[presliding] - expected[presliding]) < 0.01 * z[presliding] + 1e-10)
    # then sliding: the force levels out at the breakaway level g(v) (+ sigma2 v), never above F_s
    assert x[-1] > 6 * p.static_friction_n / p.bristle_stiffness_n_m
    steady = lugre_static_force(v[-1], p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s,
                                p.viscous_damping_n_s_m)
    assert friction[-1] == pytest.approx(steady, rel=5e-3)
    assert 0.99 * p.static_friction_n < friction[-1] and friction.max() <= 1.001 * p.static_friction_n


def test_no_dry_friction_is_viscous_only():
    m = make(**QUIET, **NO_FRICTION)
    for k in range(300):
        m.step(command_sequence(k * 1e-3), 1e-3)
    s = m.true_state()
    assert s["bristle_deflection_m"] == 0.0
    assert s["friction_force_n"] == m.params.viscous_damping_n_s_m * s["v_m_s"]


# ------------------------------------------------------ rolling-force disturbance
ROLLING_KEYS = {"roll_eccentricity_force_n", "roll_speed_hz", "roll_eccentricity_phase_rad",
                "entry_thickness_force_std_n", "entry_thickness_correlation_s"}


def test_rolling_preset_is_the_rig_with_strip_in_the_gap():
    rig, rolling = PRESETS.load("wang2022_rig"), PRESETS.load("wang2022_rolling")
    assert set(rig) == set(rolling)
    differ = {k for k in rig if rig[k] != rolling[k]}
    assert differ == {"preset", "roll_eccentricity_force_n", "entry_thickness_force_std_n"}
    assert rig["roll_eccentricity_force_n"] == 0.0 and rig["entry_thickness_force_std_n"] == 0.0
    p = PumpCylinderParams.from_mapping(rolling)
    assert (p.roll_eccentricity_force_n, p.roll_speed_hz, p.entry_thickness_force_std_n,
            p.entry_thickness_correlation_s) == (1000.0, 0.4, 500.0, 0.5)
    # the paper's rig: no disturbance, the load is the rig's constant d
    m = PumpCylinderModel(PumpCylinderParams.from_mapping(rig))
    for _ in range(100):
        m.step(HOLDING_V, 1e-3)
        assert m.true_state()["load_force_n"] == rig["load_force_n"]


def _thickness(p: PumpCylinderParams, n: int, dt: float = 1e-3) -> np.ndarray:
    m = PumpCylinderModel(p)
    out = []
    for _ in range(n):
        m.measure_values()
        m.step(HOLDING_V, dt)
        out.append(m.true_state()["thickness_force_n"])
    return np.array(out)


def test_entry_thickness_force_is_the_stated_gauss_markov_process():
    """Exact discretisation: stationary std sigma_h, one-tick correlation exp(-dt/tau_h)."""
    p = PumpCylinderParams(**QUIET, entry_thickness_force_std_n=500.0, entry_thickness_correlation_s=0.5)
    dt = 0.05  # long ticks: the exact update holds for any dt, and 400 s take 8000 steps
    f = _thickness(p, 8000, dt)[100:]
    assert np.std(f) == pytest.approx(500.0, rel=0.1)
    assert abs(np.mean(f)) < 100.0
    rho = np.corrcoef(f[:-1], f[1:])[0, 1]
    assert rho == pytest.approx(math.exp(-dt / 0.5), abs=0.02)
    # the load the piston feels includes it, held over the tick
    m = PumpCylinderModel(p)
    m.step(HOLDING_V, dt)
    s = m.true_state()
    assert s["load_force_n"] == p.load_force_n + s["thickness_force_n"] and s["thickness_force_n"] != 0.0


def test_entry_thickness_force_is_its_own_stream_of_the_seed():
    base = dict(QUIET, entry_thickness_force_std_n=500.0)
    f = _thickness(PumpCylinderParams(**base), 300)
    assert np.array_equal(f, _thickness(PumpCylinderParams(**base), 300))  # deterministic per seed
    # the sensor noise draws (other std, other channels noisy) do not change it
    noisy = dict(base, position_noise_std_m=1e-6, pressure_noise_std_pa=2e4, motor_speed_noise_std_rad_s=1.0)
    assert np.array_equal(f, _thickness(PumpCylinderParams(**noisy), 300))
    assert not np.array_equal(f, _thickness(PumpCylinderParams(**base, seed=1), 300))
    # its std scales the same draws
    double = _thickness(PumpCylinderParams(**dict(base, entry_thickness_force_std_n=1000.0)), 300)
    assert np.allclose(double, 2.0 * f, rtol=1e-12, atol=0.0)


def test_eccentricity_force_and_a_disturbance_change_while_running():
    p = PumpCylinderParams.from_mapping(dict(PRESETS.load("wang2022_rolling"), **QUIET))
    m = PumpCylinderModel(p)
    for _ in range(1000):
        m.step(HOLDING_V, 1e-3)
    s = m.true_state()
    ecc = p.roll_eccentricity_force_n * math.sin(2 * math.pi * p.roll_speed_hz * s["time_s"])
    assert s["eccentricity_force_n"] == pytest.approx(ecc, rel=1e-12)
    assert s["load_force_n"] == pytest.approx(p.load_force_n + ecc + s["thickness_force_n"], rel=1e-15)
    previous = m.update_parameters({"roll_eccentricity_force_n": 3000.0, "entry_thickness_force_std_n": 0.0})
    assert previous == {"roll_eccentricity_force_n": 1000.0, "entry_thickness_force_std_n": 500.0}
    after = m.true_state()
    assert after["eccentricity_force_n"] == pytest.approx(3.0 * s["eccentricity_force_n"], rel=1e-12)
    assert after["thickness_force_n"] == s["thickness_force_n"]  # the state is kept ...
    # ... and decays with tau_h once no new draws enter
    for _ in range(500):
        m.step(HOLDING_V, 1e-3)
    assert m.true_state()["thickness_force_n"] == pytest.approx(s["thickness_force_n"] * math.exp(-0.5 / 0.5),
                                                                rel=1e-9)
    # the acceleration jumps by the change of the load over the mass
    before = m.true_state()
    m.update_parameters({"load_force_n": 4.5e4})
    assert m.true_state()["a_m_s2"] == pytest.approx(before["a_m_s2"] - (4.5e4 - p.load_force_n) / p.mass_kg,
                                                     abs=1e-9)


def test_initial_equilibrium_holds_the_load_at_t0():
    """With an eccentricity phase the load at t = 0 is d + F_ecc sin(phi): the start holds it."""
    p = PumpCylinderParams(**QUIET, roll_eccentricity_force_n=2000.0, roll_eccentricity_phase_rad=math.pi / 2)
    m = PumpCylinderModel(p)
    s = m.true_state()
    assert s["load_force_n"] == pytest.approx(4.2e4, rel=1e-12)
    assert s["load_pressure_pa"] * p.piston_area_m2 == pytest.approx(4.2e4, rel=1e-12)
    assert s["a_m_s2"] == pytest.approx(0.0, abs=1e-9)


def test_preset_is_table_1_and_registry_builds_it():
    mapping = PRESETS.load("wang2022_rig")
    p = PumpCylinderParams.from_mapping(mapping)
    assert p.total_volume_m3() == pytest.approx(9.15e-4)
    assert PumpCylinderParams().total_leakage_m3_s_pa() == pytest.approx(9e-11)  # Table 1: Ct = C_ic + C_ec/2 + C_ip + C_ep/2
    assert p.total_leakage_m3_s_pa() == pytest.approx(1.4 * 9e-11)  # the rig: worn pump and seals
    assert (p.piston_area_m2, p.mass_kg, p.viscous_damping_n_s_m) == (0.1134, 500.0, 150.0)
    # the parameter class's defaults are Table 1 and eq. (39); the rig differs where its docs say
    d = PumpCylinderParams()
    assert (d.spring_stiffness_n_m, d.bulk_modulus_pa, d.load_force_n) == (9e7, 6.5e8, 4e4)
    assert (d.deadzone_right_break_mv, d.deadzone_left_break_mv) == (27.92, -47.31)
    assert (d.deadzone_right_slope_rpm_mv, d.deadzone_left_slope_rpm_mv) == (0.1364, 0.142)
    assert p.spring_stiffness_n_m == 9e7
    assert p.pump_displacement_m3_rev == pytest.approx(8e-3 * 1e-3)  # 8e-3 L/r
    # seal friction (assumptions, docs): 0.13-0.19 % of the cylinder's 1.13 MN
    assert (p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s) == (1500.0, 2200.0, 5e-4)
    assert (p.bristle_stiffness_n_m, p.bristle_damping_n_s_m) == (1e8, 2.2e5)
    assert p.bristle_damping_n_s_m / (2 * math.sqrt(p.bristle_stiffness_n_m * p.mass_kg)) == pytest.approx(0.49, abs=0.01)
    differences = plant_spec("pump_cylinder").rig_differences
    assert dataclasses.replace(p, **{k: getattr(d, k) for k in differences}) == d
    model = make_plant("pump_cylinder", {k: v for k, v in mapping.items() if k != "preset"})
    assert isinstance(model, PumpCylinderModel) and model.params == p


def test_from_mapping_rejects_unknown_names():
    with pytest.raises(ValueError, match="did you mean 'mass_kg'"):
        PumpCylinderParams.from_mapping({"mass_kgs": 1.0})


def test_benchmark_prints_its_figures(capsys):
    out = pc.benchmark(seconds=0.05, repeats=1)
    assert out["substeps_per_step"] == 9.0 and out["step_us"] > 0.0
    assert "pump_cylinder @ dt=1 ms" in capsys.readouterr().out
