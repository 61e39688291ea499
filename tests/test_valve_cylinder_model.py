"""Tests of the valve-controlled cylinder plant (Guan & Pan 2008), eh_plant_sim.models.valve_cylinder."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from eh_plant_sim.presets import PRESETS
from eh_plant_sim.registry import plant_spec
from eh_plant_sim.instruments import analog_lag_coefficients
from eh_plant_sim.models.valve_cylinder import ValveCylinderModel, ValveCylinderParams
from eh_plant_sim.models import valve_cylinder as vc
from eh_plant_sim.models.friction import lugre_static_force
from eh_plant_sim.models.integration import second_order_lag_transition

from model_runs import held_input_reference, stepped_model

QUIET = dict(
    position_noise_std_m=0.0,
    velocity_noise_std_m_s=0.0,
    acceleration_noise_std_m_s2=0.0,
    pressure_noise_std_pa=0.0,
)
#: the instruments out of the way: no noise, ideal A/D, no low-pass (readings = truth)
IDEAL = dict(QUIET, adc_bits=0, signal_lowpass_hz=0.0)
NO_DRY_FRICTION = dict(coulomb_friction_n=0.0, static_friction_n=0.0)


def make(**kw) -> ValveCylinderModel:
    return ValveCylinderModel(ValveCylinderParams(**kw))


# ---------------------------------------------------------------- reference ODE
def reference_rhs(p: ValveCylinderParams):
    """Independent restatement of the model ODE (7 states incl. the spool and the bristle) for solve_ivp.

    Eq. (1) + LuGre seal friction (Canudas de Wit et al. 1995), eq. (2) continuity,
    eq. (5) flows with the spool position and the regularised sqrt, second-order spool.
    Valid away from end stops and pressure clamps.
    """
    A = p.piston_area_m2
    wn = 2 * math.pi * p.valve_bandwidth_hz
    zeta = p.valve_damping_ratio
    pl = p.orifice_laminar_pressure_pa
    Ps, Pr = p.supply_pressure_pa, p.return_pressure_pa

    def sq(d):
        return d / (d * d + pl * pl) ** 0.25

    def f(t, y, u):
        x, v, p1, p2, xs, vs, z = y
        xe = max(-p.valve_spool_limit_v, min(p.valve_spool_limit_v, xs))
        if xe >= 0:
            q1 = p.valve_gain_1_m3_s_v_sqrtpa * xe * sq(Ps - p1)
            q2 = p.valve_gain_2_m3_s_v_sqrtpa * xe * sq(p2 - Pr)
        else:
            q1 = p.valve_gain_1_m3_s_v_sqrtpa * xe * sq(p1 - Pr)
            q2 = p.valve_gain_2_m3_s_v_sqrtpa * xe * sq(Ps - p2)
        if p.static_friction_n > 0.0:
            g = p.coulomb_friction_n + (p.static_friction_n - p.coulomb_friction_n) * math.exp(
                -((v / p.stribeck_velocity_m_s) ** 2))
            dz = v - p.bristle_stiffness_n_m * abs(v) * z / g
        else:
            dz = 0.0
        fric = p.bristle_stiffness_n_m * z + p.bristle_damping_n_s_m * dz + p.viscous_friction_n_s_m * v
        a = ((p1 - p2) * A - p.spring_stiffness_n_m * x - p.external_force_n - fric) / p.mass_kg
        leak = p.leakage_coefficient_m3_s_pa * (p1 - p2)
        dp1 = p.bulk_modulus_pa / (p.volume_1_m3 + A * x) * (q1 - A * v - leak)
        dp2 = p.bulk_modulus_pa / (p.volume_2_m3 - A * x) * (A * v + leak - q2)
        return [v, a, dp1, dp2, vs, wn * wn * (u - xs) - 2 * zeta * wn * vs, dz]

    return f


def command_sequence(t: float) -> float:
    """Sine plus a square wave (spool steps), keeps the piston within about +-0.09 m."""
    return 1.5 * math.sin(math.pi * t) + (0.8 if (t % 0.7) < 0.35 else -0.8)


def stick_slip_command(t: float) -> float:
    """A slow reversal at creep speed: stick-slip (|v| below the Stribeck velocity), then a reversal."""
    return 0.05 * math.cos(math.pi * t / 1.5)


COMMANDS = {"sine_square": command_sequence, "stick_slip": stick_slip_command}


def run_reference(p, dt, n, command=command_sequence):
    f = reference_rhs(p)
    y = [p.initial_position_m, 0.0, p.supply_pressure_pa / 2, p.supply_pressure_pa / 2, 0.0, 0.0, 0.0]
    atol = [1e-12, 1e-10, 1e-3, 1e-3, 1e-10, 1e-7, 1e-14]
    return held_input_reference(f, y, dt, n, lambda t: (command(t),), rtol=1e-11, atol=atol)


def run_model(model, dt, n, command=command_sequence):
    return stepped_model(model, dt, n, command, ("x_m", "v_m_s", "p1_pa", "p2_pa", "spool_V", "spool_rate_V_s",
                                                 "bristle_deflection_m"))


@pytest.fixture(scope="module", params=list(COMMANDS))
def reference_1ms(request):
    p = ValveCylinderParams(**QUIET)
    return request.param, run_reference(p, 1e-3, 1500, COMMANDS[request.param])


def _errors(a, b, p):
    """Worst position error / stroke, pressure error / Ps, bristle error / its sliding deflection F_c/sigma0."""
    ex = np.max(np.abs(a[:, 0] - b[:, 0])) / p.stroke_m
    ep = np.max(np.abs(a[:, 2:4] - b[:, 2:4])) / p.supply_pressure_pa
    ez = np.max(np.abs(a[:, 6] - b[:, 6])) / (p.coulomb_friction_n / p.bristle_stiffness_n_m)
    return ex, ep, ez


def test_reference_runs_cover_motion_and_stick_slip(reference_1ms):
    """The sine + square run moves well off the stops; the slow one sticks and slips, then reverses."""
    name, ref = reference_1ms
    x, v, z = ref[:, 0], ref[:, 1], ref[:, 6]
    p = ValveCylinderParams()
    z_sliding = p.coulomb_friction_n / p.bristle_stiffness_n_m
    if name == "sine_square":
        assert 0.03 < np.max(np.abs(x)) < 0.12, "test trajectory should move well but stay off the stops"
        assert np.max(np.abs(v)) > 0.1
    else:
        assert np.max(np.abs(v)) < 2.0 * p.stribeck_velocity_m_s  # creep: on the Stribeck curve's falling part
        first, second = v[:700], v[800:]
        assert np.count_nonzero(np.diff(np.sign(first))) > 20, "stick-slip: the piston stops and slips again"
        assert np.min(first) < 0.0 < np.max(first)  # it even springs back while stuck (pre-sliding)
        assert np.all(second < 0.0) and np.all(z[900:] < -z_sliding)  # reversed: sliding the other way
    assert np.max(np.abs(z)) > z_sliding  # the Stribeck hump: beyond F_c / sigma0


def test_integrator_converges_to_tight_reference(reference_1ms):
    name, ref = reference_1ms
    p = ValveCylinderParams(**QUIET, integrator_max_substep_s=1e-4)
    got = run_model(ValveCylinderModel(p), 1e-3, len(ref), COMMANDS[name])
    ex, ep, ez = _errors(got, ref, p)
    assert ex < 1e-6 and ep < 1e-6 and ez < 1e-3, (ex, ep, ez)
    assert np.max(np.abs(got[:, 4] - ref[:, 4])) < 1e-6  # spool (exact discretisation)


def test_default_substep_accuracy_far_below_the_instruments(reference_1ms):
    name, ref = reference_1ms
    p = ValveCylinderParams(**QUIET)
    got = run_model(ValveCylinderModel(p), 1e-3, len(ref), COMMANDS[name])
    ex, ep, ez = _errors(got, ref, p)
    # worst case over the run: < 0.1 um position (LSB 73 um), < 200 Pa pressure (LSB 2441 Pa),
    # < 1 % of the sliding bristle deflection (20 um)
    assert ex * p.stroke_m < 0.1e-6, ex
    assert ep * p.supply_pressure_pa < 200.0, ep
    assert ez < 0.01, ez


def test_long_ticks_use_substeps():
    """dt = 10 ms ticks (many internal sub-steps), asymmetric valve, leakage and a load."""
    p = ValveCylinderParams(**QUIET, integrator_max_substep_s=1e-4, valve_gain_2_m3_s_v_sqrtpa=2.8e-8,
                            leakage_coefficient_m3_s_pa=2e-12, external_force_n=300.0,
                            initial_pressures_equilibrium=False, initial_pressure_1_pa=3e6, initial_pressure_2_pa=3e6)
    ref = run_reference(p, 1e-2, 150)
    got = run_model(ValveCylinderModel(p), 1e-2, 150)
    ex, ep, ez = _errors(got, ref, p)
    assert ex < 1e-6 and ep < 1e-6 and ez < 1e-3, (ex, ep, ez)


def test_spool_transition_matches_expm():
    """The model's real-arithmetic kernel and integration's complex form are both expm(M h)."""
    from scipy.linalg import expm

    out = np.zeros(6)
    for zeta in (0.3, 0.7, 1.0, 1.0 + 1e-9, 1.8):
        wn = 2 * math.pi * 100
        M = np.array([[0.0, 1.0], [-wn * wn, -2 * zeta * wn]])
        np.testing.assert_allclose(
            np.array(second_order_lag_transition(wn, zeta, 3e-4)).reshape(2, 2), expm(M * 3e-4), rtol=1e-9, atol=1e-12
        )
        vc._lag_transition(wn, zeta, 3e-4, out, 2)
        np.testing.assert_allclose(out[2:].reshape(2, 2), expm(M * 3e-4), rtol=1e-9, atol=1e-12)


# --------------------------------------------------------------- invariants
@pytest.mark.parametrize("load_n", [0.0, 1500.0, -800.0])
def test_closed_valve_without_leakage_holds_equilibrium(load_n):
    m = make(**QUIET, leakage_coefficient_m3_s_pa=0.0, external_force_n=load_n, initial_position_m=0.02)
    s0 = m.true_state()
    # eq. (1) at rest: (P1 - P2) A = K x + F_load
    assert (s0["p1_pa"] - s0["p2_pa"]) * m.params.piston_area_m2 == pytest.approx(7000 * 0.02 + load_n, rel=1e-12)
    assert s0["a_m_s2"] == pytest.approx(0.0, abs=1e-9)
    for _ in range(2000):
        m.step(0.0, 1e-3)
    s = m.true_state()
    assert s["x_m"] == pytest.approx(0.02, abs=1e-12)
    assert s["v_m_s"] == pytest.approx(0.0, abs=1e-12)
    assert s["p1_pa"] == pytest.approx(s0["p1_pa"], abs=1e-6)
    assert s["p2_pa"] == pytest.approx(s0["p2_pa"], abs=1e-6)
    assert m.time_s == pytest.approx(2.0, abs=1e-12)


def test_leakage_equalises_pressures_with_closed_valve():
    m = make(**QUIET, **NO_DRY_FRICTION, leakage_coefficient_m3_s_pa=1e-11, spring_stiffness_n_m=0.0,
             initial_pressures_equilibrium=False, initial_pressure_1_pa=4e6, initial_pressure_2_pa=2e6,
             viscous_friction_n_s_m=5000.0)
    for _ in range(3000):
        m.step(0.0, 1e-3)
    s = m.true_state()
    assert abs(s["p1_pa"] - s["p2_pa"]) < 0.05 * 2e6
    assert s["v_m_s"] > 0.0 or s["x_m"] > 0.0  # the piston moved towards chamber 2


def test_mirror_symmetry_for_opposite_commands():
    kw = dict(QUIET, volume_1_m3=2.4e-4, volume_2_m3=2.4e-4)
    a, b = make(**kw), make(**kw)
    for k in range(1500):
        u = command_sequence(k * 1e-3)
        a.step(u, 1e-3)
        b.step(-u, 1e-3)
        sa, sb = a.true_state(), b.true_state()
        assert sa["x_m"] == pytest.approx(-sb["x_m"], abs=1e-12)
        assert sa["v_m_s"] == pytest.approx(-sb["v_m_s"], abs=1e-10)
        assert sa["p1_pa"] == pytest.approx(sb["p2_pa"], abs=1e-5)
        assert sa["p2_pa"] == pytest.approx(sb["p1_pa"], abs=1e-5)
        assert sa["bristle_deflection_m"] == pytest.approx(-sb["bristle_deflection_m"], abs=1e-15)


def test_steady_velocity_matches_orifice_flow_balance():
    """Constant command, no spring: A*v = g*u*sqrt(Ps - P1) with P1 - P2 = friction/A (eqs 1, 2, 5).

    At steady sliding the seal friction is the LuGre static map g(v) + sigma2 v (dz/dt = 0).
    """
    p = ValveCylinderParams(**QUIET, spring_stiffness_n_m=0.0, volume_1_m3=2.4e-4, volume_2_m3=2.4e-4,
                            initial_position_m=-0.1)
    m = ValveCylinderModel(p)
    u = 2.0
    for _ in range(300):
        m.step(u, 1e-3)
    s = m.true_state()
    A, g, Ps = p.piston_area_m2, p.valve_gain_1_m3_s_v_sqrtpa, p.supply_pressure_pa
    v = 0.1
    for _ in range(50):  # fixed point of the steady flow balance
        friction = lugre_static_force(v, p.coulomb_friction_n, p.static_friction_n, p.stribeck_velocity_m_s,
                                      p.viscous_friction_n_s_m)
        dp = friction / A
        v = g * u * math.sqrt((Ps - dp) / 2) / A
    assert s["v_m_s"] == pytest.approx(v, rel=2e-3)
    assert s["friction_force_n"] == pytest.approx(friction, rel=1e-3)
    g_v = p.coulomb_friction_n + (p.static_friction_n - p.coulomb_friction_n) * math.exp(
        -((v / p.stribeck_velocity_m_s) ** 2))
    assert s["bristle_deflection_m"] == pytest.approx(g_v / p.bristle_stiffness_n_m, rel=1e-6)
    assert s["q1_m3_s"] == pytest.approx(A * v, rel=2e-3)
    assert s["p1_pa"] - s["p2_pa"] == pytest.approx(dp, rel=2e-2)


def test_acceleration_is_force_balance_derivative_of_velocity():
    m = make(**QUIET)
    dt = 1e-3
    for k in range(400):
        m.step(command_sequence(k * dt), dt)
    s0 = m.true_state()
    m.step(command_sequence(400 * dt), 1e-6)
    s1 = m.true_state()
    assert s0["a_m_s2"] == pytest.approx((s1["v_m_s"] - s0["v_m_s"]) / 1e-6, rel=1e-3, abs=1e-4)
    # the accelerometer measures that quantity: its first sample is it, to half an LSB
    lsb = 2 * m.params.acceleration_range_m_s2 / 2**m.params.adc_bits
    assert abs(m.measure()[2] - s1["a_m_s2"]) <= 0.5 * lsb + 1e-12
    ideal = make(**IDEAL)
    for k in range(401):
        ideal.step(command_sequence(k * dt), dt if k < 400 else 1e-6)
    assert ideal.measure()[2] == ideal.true_state()["a_m_s2"] == s1["a_m_s2"]


@pytest.mark.parametrize("preset", ["guan2008_nominal", "guan2008_long_pipes"])
def test_fuzz_stays_physical(preset):
    mapping = PRESETS.load(preset)
    p = ValveCylinderParams.from_mapping(mapping)
    m = ValveCylinderModel(p)
    rng = np.random.default_rng(1234)
    lo_p, hi_p = p.cavitation_pressure_pa, p.supply_pressure_pa
    stats = {"stop": 0, "p_hi": 0, "p_lo": 0}
    u = 0.0
    for k in range(4000):
        if k % 400 == 0:  # segments: long extreme holds (end stops) or random chatter
            mode = rng.integers(3)
            hold = rng.choice([-10.0, 10.0, 1e9, -math.inf])
        if mode == 0:
            u = hold
        elif rng.random() < 0.3:
            u = rng.choice([-10.0, 10.0, 0.0, math.nan]) if rng.random() < 0.2 else rng.uniform(-12.0, 12.0)
        dt = 1e-3 if k % 97 else rng.choice([1e-4, 5e-3, 2e-2])
        m.step(u, dt)
        s = m.true_state()
        assert all(math.isfinite(val) for val in s.values()), s
        assert -p.stroke_m / 2 <= s["x_m"] <= p.stroke_m / 2
        assert lo_p <= s["p1_pa"] <= hi_p and lo_p <= s["p2_pa"] <= hi_p, s
        assert -10.0 <= s["command_V"] <= 10.0
        assert np.all(np.isfinite(m.measure()))
        stats["stop"] += s["end_stop_contact"] != 0.0
        stats["p_hi"] += max(s["p1_pa"], s["p2_pa"]) == hi_p
        stats["p_lo"] += min(s["p1_pa"], s["p2_pa"]) == lo_p
    assert min(stats.values()) > 50, stats  # the fuzz did reach the stops and both pressure clamps


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_end_stop_pins_piston_without_passing(sign):
    m = make(**QUIET)
    xmax = m.params.stroke_m / 2
    hit = None
    for k in range(3000):
        m.step(sign * 10.0, 1e-3)
        s = m.true_state()
        assert abs(s["x_m"]) <= xmax
        if hit is None and s["end_stop_contact"] == sign and s["v_m_s"] == 0.0:
            hit, z_hit = k, s["bristle_deflection_m"]
        if hit is not None:
            assert s["bristle_deflection_m"] == z_hit  # frozen while the piston rests on the stop
    assert hit is not None and hit < 1500
    s = m.true_state()
    assert s["x_m"] == sign * xmax and s["v_m_s"] == 0.0 and s["a_m_s2"] == 0.0
    hi, lo = (s["p1_pa"], s["p2_pa"]) if sign > 0 else (s["p2_pa"], s["p1_pa"])
    assert hi > 0.99 * m.params.supply_pressure_pa and lo < 0.01 * m.params.supply_pressure_pa
    # the seal does not slide on the stop: the bristle holds the deflection it arrived with
    z = s["bristle_deflection_m"]
    assert sign * z > 0.0
    assert s["friction_force_n"] == m.params.bristle_stiffness_n_m * z
    # a 0.3 s burst of the opposite command leaves the stop again
    for _ in range(300):
        m.step(-sign * 10.0, 1e-3)
    assert abs(m.true_state()["x_m"]) < xmax - 0.01


def test_command_clamp_nan_and_dt_validation():
    m = make(**QUIET)
    m.step(55.0, 1e-3)
    assert m.true_state()["command_V"] == 10.0
    m.step(float("nan"), 1e-3)
    assert m.true_state()["command_V"] == m.safe_command
    for bad in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="dt_s"):
            m.step(0.0, bad)


def test_interface_constants_and_reset():
    m = make()
    assert m.bench == "valve_cylinder"
    assert m.signal_names == ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")
    assert m.truth_names == m.signal_names + ("spool_V", "friction_force_n", "bristle_deflection_m")
    assert m.command_name == "valve_voltage_V" and m.command_limits == (-10.0, 10.0) and m.safe_command == 0.0
    y = m.measure()
    assert y.dtype == np.float64 and y.shape == (7,)
    s0 = m.true_state()
    truth0 = m.truth_values()
    assert truth0.dtype == np.float64 and truth0.shape == (10,)
    assert truth0.tolist() == [0.0, 0.0, 0.0, 3e6, 3e6, 6e6, 0.0, 0.0, 0.0, 0.0]  # at rest, seal undeflected
    first = m.measure_values()
    for _ in range(100):
        m.step(3.0, 1e-3)
        m.measure_values()
    assert m.time_s == pytest.approx(0.1, abs=1e-15)
    truth = m.truth_values()
    assert truth.tolist() == [m.true_state()[name] for name in m.truth_names]
    truth[0] = 1.0  # a fresh array: the model's state is not behind it
    assert m.truth_values()[0] != 1.0
    m.reset()
    assert m.time_s == 0.0 and m.true_state() == s0
    assert m.measure().tolist() == y.tolist() and m.measure_values() == first  # DAQ filters and noise restart


# ------------------------------------------------------------ parameters
def test_params_defaults_and_roundtrip():
    p = ValveCylinderParams()
    assert p.piston_area_m2 == pytest.approx(math.pi / 4 * (0.040**2 - 0.022**2))
    assert (p.mass_kg, p.spring_stiffness_n_m, p.bulk_modulus_pa) == (100.0, 7000.0, 7e8)
    assert (p.volume_1_m3, p.volume_2_m3, p.supply_pressure_pa, p.stroke_m) == (2.2e-4, 2.5e-4, 6e6, 0.3)
    assert ValveCylinderParams.from_mapping(p.to_mapping()) == p
    assert ValveCylinderParams.from_mapping({}) == p
    assert ValveCylinderParams.from_mapping({"mass_kg": 120}).mass_kg == 120.0  # int accepted for float
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.mass_kg = 1.0  # type: ignore[misc]


def test_params_error_texts_name_range_and_suggest():
    with pytest.raises(ValueError, match=r"0 < volume_1_m3 <= 1"):
        ValveCylinderParams.from_mapping({"volume_1_m3": -1.0})
    with pytest.raises(ValueError, match="did you mean 'mass_kg'"):
        ValveCylinderParams.from_mapping({"mass_kgg": 100.0})
    with pytest.raises(ValueError, match="volume_1_m3"):
        ValveCylinderParams(volume_1_m3=-1.0)  # direct construction validates too


# ----------------------------------------------------------------- friction
@pytest.mark.parametrize("push_n, sticks", [(55.0, True), (-55.0, True), (70.0, False), (-70.0, False)])
def test_seal_sticks_below_breakaway_and_slides_above(push_n, sticks):
    """A load ramped slowly onto the piston; closed valve, no hydraulic force (be = 1 Pa), no spring, 2 m stroke.

    Below F_s = 60 N the seal holds: it deflects (pre-sliding, z = F/sigma0) and the
    piston stops within a fraction of a millimetre. Above F_s it breaks away and slides
    at (F - F_c)/sigma2, the friction back at F_c + sigma2 v.
    """
    m = make(**IDEAL, bulk_modulus_pa=1.0, spring_stiffness_n_m=0.0, leakage_coefficient_m3_s_pa=0.0,
             initial_pressures_equilibrium=False, stroke_m=2.0, volume_1_m3=1e-3, volume_2_m3=1e-3)
    p = m.params
    for k in range(1, 501):  # 0.5 s ramp: quasi-static, no overshoot past breakaway
        m.update_parameters({"external_force_n": -push_n * k / 500})
        m.step(0.0, 1e-3)
    for _ in range(3000):
        m.step(0.0, 1e-3)
    s = m.true_state()
    if sticks:
        assert abs(s["v_m_s"]) < 1e-9
        assert s["friction_force_n"] == pytest.approx(push_n, rel=1e-6)
        assert s["bristle_deflection_m"] == pytest.approx(push_n / p.bristle_stiffness_n_m, rel=1e-6)
        assert 0.0 < s["x_m"] / math.copysign(1.0, push_n) < 2e-4  # pre-sliding creep, then held
    else:
        v = (push_n - math.copysign(p.coulomb_friction_n, push_n)) / p.viscous_friction_n_s_m
        assert s["v_m_s"] == pytest.approx(v, rel=1e-3)
        assert abs(s["x_m"]) > 0.1


# -------------------------------------------------------------- instruments
def test_the_rigs_instruments_are_the_papers_12_bit_daq():
    from eh_msgs_util.timebase import TICK_PERIOD_S

    m = make()
    assert vc.DAQ_SAMPLE_PERIOD_S == TICK_PERIOD_S  # one sample per bench tick
    daq = m.instruments
    assert daq.signal_names == m.signal_names and not daq.derived  # every signal has its transducer
    by = {t.name: t for t in daq.transducers}
    assert [by[name].truth_index for name in m.signal_names] == list(range(7))
    spans = {"x_m": (-0.15, 0.3), "v_m_s": (-0.5, 1.0), "a_m_s2": (-20.0, 40.0),
             "p1_pa": (0.0, 1e7), "p2_pa": (0.0, 1e7), "ps_pa": (0.0, 1e7), "pr_pa": (0.0, 1e7)}
    for name, (origin, span) in spans.items():
        t = by[name]
        assert (t.origin, t.lsb, t.codes) == (origin, span / 4096, 4096), name
        assert (t.bandwidth_hz, t.lowpass_hz) == (250.0, 0.0), name  # the analog filter, before the A/D
    assert by["x_m"].lsb == pytest.approx(73.2e-6, rel=1e-3) and by["v_m_s"].lsb == pytest.approx(0.244e-3, rel=1e-3)
    assert [by[n].noise_std for n in m.signal_names] == [1e-5, 5e-4, 0.05, 2e3, 2e3, 2e3, 2e3]


def test_readings_are_the_codes_of_the_converter():
    fs = 1e7
    lsb = fs / 4096
    base = 1000 * lsb
    kw = dict(QUIET, initial_pressures_equilibrium=False, initial_pressure_2_pa=3e6)
    y0 = make(**kw, initial_pressure_1_pa=base + 0.3 * lsb).measure()
    y1 = make(**kw, initial_pressure_1_pa=base + 1.3 * lsb).measure()
    assert y0[3] == base and y1[3] - y0[3] == pytest.approx(lsb, rel=1e-12)
    for v in y0[3:]:
        assert v / lsb == pytest.approx(round(v / lsb), abs=1e-9)
    # position: bipolar over the stroke, 73 um codes; the stop at +0.15 m reads the top code
    step = 0.3 / 4096
    x = make(**QUIET, initial_position_m=0.0123456).measure()[0]
    assert x == -0.15 + math.floor((0.0123456 + 0.15) / step + 0.5) * step
    assert abs(x - 0.0123456) <= step / 2
    assert make(**QUIET, initial_position_m=0.15).measure()[0] == -0.15 + 4095 * step
    assert make(**IDEAL, initial_position_m=0.0123456).measure()[0] == 0.0123456  # adc_bits 0: ideal


def test_the_low_pass_acts_before_the_converter():
    """A supply drop of 1 MPa: the Ps reading follows the 250 Hz analog lag, tick by tick.

    Known at the ticks only, the drop reaches the filter as a ramp over the tick it
    happened in (instruments: first-order hold): y(h) = U0 + r (h - tau (1 - e^-h/tau)),
    then an exponential approach to the new value.
    """
    m = make(**dict(IDEAL, signal_lowpass_hz=250.0))
    for _ in range(10):
        m.measure_values()
        m.step(0.0, 1e-3)
    m.update_parameters({"supply_pressure_pa": 5.0e6})
    h, tau = 1e-3, 1.0 / (2.0 * math.pi * 250.0)
    after_ramp = 6.0e6 + (-1.0e6 / h) * (h - tau * (1.0 - math.exp(-h / tau)))
    for k in range(1, 6):
        expected = 5.0e6 + (after_ramp - 5.0e6) * math.exp(-(k - 1) * h / tau)
        assert m.measure_values()[5] == pytest.approx(expected, rel=1e-12)
        m.step(0.0, 1e-3)
    q = make(**QUIET)  # and through the 12-bit A/D: codes of the lagged value
    q.measure_values()
    q.update_parameters({"supply_pressure_pa": 5.0e6})
    lsb = 1e7 / 4096
    readings = [q.measure_values()[5] for _ in range(20)]
    assert readings[0] == lsb * math.floor(after_ramp / lsb + 0.5)
    assert readings[-1] == lsb * math.floor(5.0e6 / lsb + 0.5)


def test_a_parameter_change_keeps_the_filters_and_the_noise_stream():
    a, b = make(seed=4), make(seed=4)
    for k in range(100):
        assert a.measure_values() == b.measure_values()
        a.step(command_sequence(k * 1e-3), 1e-3)
        b.step(command_sequence(k * 1e-3), 1e-3)
    a.update_parameters({"signal_lowpass_hz": 250.0, "mass_kg": 100.0})  # the same values: nothing changes
    assert a.measure_values() == b.measure_values()
    a.update_parameters({"velocity_noise_std_m_s": 1e-3})
    ya, yb = np.array([a.measure_values() for _ in range(300)]), np.array([b.measure_values() for _ in range(300)])
    assert np.array_equal(np.delete(ya, 1, axis=1), np.delete(yb, 1, axis=1))  # the filters ran on
    assert not np.array_equal(ya[:, 1], yb[:, 1])  # the one channel changed


def test_seeded_noise_is_reproducible():
    def seq(model, n=200):
        out = []
        for k in range(n):
            out.append(model.measure())
            model.step(command_sequence(k * 1e-3), 1e-3)
        return np.array(out)

    a = seq(make(seed=7))
    b = seq(make(seed=7))
    c = seq(make(seed=8))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    m = make(seed=7)
    seq(m, 50)
    m.reset()
    np.testing.assert_array_equal(seq(m), a)
    # noise level of the velocity channel: raw with an ideal A/D and no filter, then through the low-pass
    sigma = ValveCylinderParams().velocity_noise_std_m_s
    raw = make(seed=3, adc_bits=0, signal_lowpass_hz=0.0)
    assert np.std([raw.measure()[1] for _ in range(4000)]) == pytest.approx(sigma, rel=0.1)
    # white noise through y_k = a y_k-1 + b0 u_k + b1 u_k-1: impulse response b0, (a b0 + b1) a^(k-1)
    a, b0, b1 = analog_lag_coefficients(250.0, 1e-3)
    gain = b0 * b0 + (a * b0 + b1) ** 2 / (1.0 - a * a)
    filtered = make(seed=3, adc_bits=0)
    assert np.std([filtered.measure()[1] for _ in range(4000)]) == pytest.approx(sigma * math.sqrt(gain), rel=0.1)


def _instrument_errors(n: int = 4000, skip: int = 1000):
    """Open-loop drive 4.5 V cos(pi t): the paper's motion (x +-0.1 m, v +-0.31 m/s at 0.5 Hz).

    Per channel: the std of (reading - truth) and its lag, the least-squares tau of
    reading(t) ~ truth(t - tau), i.e. of (reading - truth) ~ -tau d(truth)/dt.
    """
    m = ValveCylinderModel(ValveCylinderParams.from_mapping(PRESETS.load("guan2008_nominal")))
    readings, truth = np.empty((n, 7)), np.empty((n, 7))
    for k in range(n):
        readings[k] = m.measure_values()
        truth[k] = m.truth_values()[:7]
        m.step(4.5 * math.cos(math.pi * k * 1e-3), 1e-3)
    out = {}
    for i, name in enumerate(m.signal_names[:3]):
        e = (readings[:, i] - truth[:, i])[skip:]
        rate = np.gradient(truth[:, i], 1e-3)[skip:]
        out[name] = (float(np.std(e)), float(-np.sum(e * rate) / np.sum(rate * rate)), np.ptp(truth[skip:, i]))
    return out


def test_instrument_error_against_truth_is_what_the_docs_say():
    """docs/plants/valve_cylinder.md, "The rig's instruments": v and a readings against the truth."""
    err = _instrument_errors()
    assert 0.19 < err["x_m"][2] < 0.21 and 0.6 < err["v_m_s"][2] < 0.65  # the paper's motion
    std, lag, _ = err["v_m_s"]
    tau = 1.0 / (2.0 * math.pi * 250.0)  # the analog low-pass: 0.64 ms
    assert 0.4e-3 < std < 0.7e-3 and 0.85 * tau < lag < 1.1 * tau  # docs: 0.54 mm/s, 0.64 ms
    std, lag, _ = err["a_m_s2"]
    assert 0.025 < std < 0.06 and 0.85 * tau < lag < 1.1 * tau  # docs: 0.042 m/s^2, 0.62 ms
    std, lag, _ = err["x_m"]
    assert 100e-6 < std < 180e-6 and 0.85 * tau < lag < 1.1 * tau  # docs: 140 um (lag 0.64 ms x 0.31 m/s, LSB 73 um)


# ---------------------------------------------------------------- presets
PIPE_BORE_M = 0.0127  # 1/2" hose ID, docs/plants/valve_cylinder.md
PIPE_ADDED_LENGTH_M = 1.7 - 0.8


def test_presets_load_and_long_pipe_volumes():
    assert {"guan2008_nominal", "guan2008_long_pipes"} <= set(PRESETS.available())
    nom = PRESETS.load("guan2008_nominal")
    lng = PRESETS.load("guan2008_long_pipes")
    assert nom["preset"] == "guan2008_nominal" and lng["preset"] == "guan2008_long_pipes"
    pn, pl = ValveCylinderParams.from_mapping(nom), ValveCylinderParams.from_mapping(lng)
    # the defaults are the paper's values: the rig differs from them where its docs say
    datasheet = ValveCylinderParams().to_mapping()
    differences = plant_spec("valve_cylinder").rig_differences
    assert dataclasses.replace(pn, **{k: datasheet[k] for k in differences}) == ValveCylinderParams()
    dv = math.pi / 4 * PIPE_BORE_M**2 * PIPE_ADDED_LENGTH_M
    assert pl.volume_1_m3 - pn.volume_1_m3 == pytest.approx(dv, rel=1e-9)
    assert pl.volume_2_m3 - pn.volume_2_m3 == pytest.approx(dv, rel=1e-9)
    assert dataclasses.replace(pl, volume_1_m3=pn.volume_1_m3, volume_2_m3=pn.volume_2_m3) == pn


@pytest.mark.parametrize("name", ["guan2008_nominal", "guan2008_long_pipes"])
def test_preset_files_are_complete_ros_parameter_files(name):
    path = PRESETS.path(name)
    doc = yaml.safe_load(path.read_text())
    flat = doc["/**/plant"]["ros__parameters"]
    fields = {f.name: f for f in dataclasses.fields(ValveCylinderParams)}
    assert set(flat) == set(fields) | {"preset", "bench"}  # every parameter declared, nothing else
    hints = {"float": float, "int": int, "bool": bool}
    for key, value in flat.items():
        if key not in ("preset", "bench"):  # ROS 2 infers the parameter type from the YAML literal
            assert type(value) is hints[fields[key].type], (key, value)


def test_unknown_preset_lists_available():
    with pytest.raises(ValueError, match="guan2008_nominal"):
        PRESETS.load("guan2009")
    with pytest.raises(ValueError, match="available"):
        PRESETS.path("../config/guan2008_nominal")
