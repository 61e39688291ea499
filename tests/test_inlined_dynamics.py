"""The fast paths of the in-process loop give the same bits as the plain forms they replace.

The plant models' ``step`` write the right-hand side out at the four RK4 stages (one
call per stage would cost a fifth of the step), ``measure_values`` converts inline,
the trajectories evaluate with precomputed factors, ``simulate`` asks the event
scheduler only when something is due. Each is checked here against the reference
form built on the documented pieces (``_rhs``, ``sensors``, ``_quintic``, ``due``),
bit for bit, over states that visit the end stops, the valves and the saturations.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from eh_controllers.trajectories import (
    FifthOrderMove,
    ReferenceSample,
    SCurveSteps,
    Sine,
    _quintic,
)
from eh_plant_sim.events import TIME_TOLERANCE_S, EventScheduler
from eh_plant_sim.faults import FaultLayer
from eh_plant_sim.models.pneumatic_cylinder import PneumaticCylinderModel, PneumaticCylinderParams
from eh_plant_sim.models.pump_cylinder import PumpCylinderModel, PumpCylinderParams
from eh_plant_sim.models.sensors import adc_convert, quantise
from eh_plant_sim.models.valve_cylinder import ValveCylinderModel, ValveCylinderParams

DT = 1e-3


def bits(*values: float) -> tuple[int, ...]:
    """The IEEE 754 bit patterns (so that -0.0 != 0.0 and NaN == NaN)."""
    return tuple(np.array(values, dtype=np.float64).view(np.int64).tolist())


# ----------------------------------------------------------------------------- references
def reference_readings(m, a: float) -> list[float]:
    """measure() of each model with the sensors module's quantise and adc_convert (the form before inlining)."""
    p = m.params
    fs, nbits = p.pressure_full_scale_pa, p.pressure_adc_bits
    if isinstance(m, PneumaticCylinderModel):
        p1, p2 = m._p1, m._p2
        if m._noisy:
            if m._noise_pos >= len(m._noise_buf):
                m._noise_buf = m._rng.standard_normal((256, 3)).tolist()
                m._noise_pos = 0
            z = m._noise_buf[m._noise_pos]
            a += p.acceleration_noise_std_m_s2 * z[0]
            p1 += p.pressure_noise_std_pa * z[1]
            p2 += p.pressure_noise_std_pa * z[2]
        return [m._xq, m._v_meas, a, adc_convert(p1, fs, nbits), adc_convert(p2, fs, nbits), p.payload_kg(m._t)]
    if isinstance(m, PumpCylinderModel):
        vals, width, adc = [m._x, m._v, a, m._pa, m._pb, m._w], 6, (3, 4)
    else:
        vals, width, adc = [m._x, m._v, a, m._p1, m._p2, p.supply_pressure_pa, p.return_pressure_pa], 7, (3, 4, 5, 6)
    if m._noisy:
        if m._noise_pos >= len(m._noise_buf):
            m._noise_buf = m._rng.standard_normal((256, width)).tolist()
            m._noise_pos = 0
        z = m._noise_buf[m._noise_pos]
        vals = [val + s * zi for val, s, zi in zip(vals, m._stds, z)]
    vals[0] = quantise(vals[0], p.position_resolution_m)
    for i in adc:
        vals[i] = adc_convert(vals[i], fs, nbits)
    return vals


def valve_reference_step(m: ValveCylinderModel, u: float, n: int) -> tuple[float, ...]:
    """RK4 on (x, v, P1, P2) with rhs calls, the spool exact: the step before it was written out."""
    x, v, p1, p2, xs, vs = m._x, m._v, m._p1, m._p2, m._xs, m._vs
    h = DT / n
    h2, h6 = 0.5 * h, h / 6.0
    m11, m12, _, _, e11, e12, e21, e22 = m._phi(h)
    rhs, xmax = m._rhs, m._xmax
    pmin, pmax = m.params.cavitation_pressure_pa, m.params.supply_pressure_pa
    a_last = m._a_last
    for _ in range(n):
        e = xs - u
        xs_mid = u + m11 * e + m12 * vs
        xs_end = u + e11 * e + e12 * vs
        vs_end = e21 * e + e22 * vs
        k1x, k1v, k1p, k1q = rhs(x, v, p1, p2, xs)
        k2x, k2v, k2p, k2q = rhs(x + h2 * k1x, v + h2 * k1v, p1 + h2 * k1p, p2 + h2 * k1q, xs_mid)
        k3x, k3v, k3p, k3q = rhs(x + h2 * k2x, v + h2 * k2v, p1 + h2 * k2p, p2 + h2 * k2q, xs_mid)
        k4x, k4v, k4p, k4q = rhs(x + h * k3x, v + h * k3v, p1 + h * k3p, p2 + h * k3q, xs_end)
        x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        p1 += h6 * (k1p + 2.0 * (k2p + k3p) + k4p)
        p2 += h6 * (k1q + 2.0 * (k2q + k3q) + k4q)
        xs, vs = xs_end, vs_end
        a_last = k4v
        if x > xmax:
            x = xmax
            if v > 0.0:
                v = 0.0
        elif x < -xmax:
            x = -xmax
            if v < 0.0:
                v = 0.0
        p1 = pmin if p1 < pmin else (pmax if p1 > pmax else p1)
        p2 = pmin if p2 < pmin else (pmax if p2 > pmax else p2)
    return x, v, p1, p2, xs, vs, a_last


def pump_reference_step(m: PumpCylinderModel, u: float, n: int) -> tuple[float, ...]:
    x, v, pa, pb, w = m._x, m._v, m._pa, m._pb, m._w
    ws = m.speed_setpoint_rad_s(u)
    h = DT / n
    h2, h6 = 0.5 * h, h / 6.0
    f_half, f_full = m._decay(h)
    rhs, xmax = m._rhs, m._xmax
    pmin, pmax = m.params.cavitation_pressure_pa, m.params.relief_pressure_pa
    for _ in range(n):
        e = w - ws
        w_mid = ws + f_half * e
        w_end = ws + f_full * e
        k1x, k1v, k1a, k1b = rhs(x, v, pa, pb, w)
        k2x, k2v, k2a, k2b = rhs(x + h2 * k1x, v + h2 * k1v, pa + h2 * k1a, pb + h2 * k1b, w_mid)
        k3x, k3v, k3a, k3b = rhs(x + h2 * k2x, v + h2 * k2v, pa + h2 * k2a, pb + h2 * k2b, w_mid)
        k4x, k4v, k4a, k4b = rhs(x + h * k3x, v + h * k3v, pa + h * k3a, pb + h * k3b, w_end)
        x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        pa += h6 * (k1a + 2.0 * (k2a + k3a) + k4a)
        pb += h6 * (k1b + 2.0 * (k2b + k3b) + k4b)
        w = w_end
        if x > xmax:
            x = xmax
            if v > 0.0:
                v = 0.0
        elif x < -xmax:
            x = -xmax
            if v < 0.0:
                v = 0.0
        pa = pmin if pa < pmin else (pmax if pa > pmax else pa)
        pb = pmin if pb < pmin else (pmax if pb > pmax else pb)
    return x, v, pa, pb, w


def pneumatic_reference_step(m: PneumaticCylinderModel, u: float, n: int) -> tuple[float, ...]:
    x, v, p1, p2, s, sd = m._x, m._v, m._p1, m._p2, m._s, m._sd
    st = m._spool_target(u)
    t0 = m._t
    m0, _ = m._mass(t0)
    h = DT / n
    h2, h6 = 0.5 * h, h / 6.0
    m11, m12, _, _, e11, e12, e21, e22 = m._phi(h)
    rhs, L = m._rhs, m._L
    pp = m.params
    m_base = pp.piston_rod_mass_kg + pp.payload_initial_kg
    rate = pp.payload_fill_rate_kg_s
    t_fill, t_full = pp.payload_fill_start_s, m._m_end
    filling = rate > 0.0 and t0 + DT > t_fill and t0 < t_full
    pmin, pmax = pp.pressure_floor_pa, m._ps
    a_last = m._a_last
    for i in range(n):
        if filling:
            ta = t0 + i * h
            tb, tc = ta + h2, ta + h
            ma = m_base + rate * (min(ta, t_full) - t_fill if ta > t_fill else 0.0)
            mb = m_base + rate * (min(tb, t_full) - t_fill if tb > t_fill else 0.0)
            mc = m_base + rate * (min(tc, t_full) - t_fill if tc > t_fill else 0.0)
            mda = rate if t_fill <= ta < t_full else 0.0
            mdb = rate if t_fill <= tb < t_full else 0.0
            mdc = rate if t_fill <= tc < t_full else 0.0
        else:
            ma = mb = mc = m0
            mda = mdb = mdc = 0.0
        e = s - st
        s_mid = st + m11 * e + m12 * sd
        s_end = st + e11 * e + e12 * sd
        sd_end = e21 * e + e22 * sd
        k1x, k1v, k1p, k1q = rhs(x, v, p1, p2, s, ma, mda)
        k2x, k2v, k2p, k2q = rhs(x + h2 * k1x, v + h2 * k1v, p1 + h2 * k1p, p2 + h2 * k1q, s_mid, mb, mdb)
        k3x, k3v, k3p, k3q = rhs(x + h2 * k2x, v + h2 * k2v, p1 + h2 * k2p, p2 + h2 * k2q, s_mid, mb, mdb)
        k4x, k4v, k4p, k4q = rhs(x + h * k3x, v + h * k3v, p1 + h * k3p, p2 + h * k3q, s_end, mc, mdc)
        x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        p1 += h6 * (k1p + 2.0 * (k2p + k3p) + k4p)
        p2 += h6 * (k1q + 2.0 * (k2q + k3q) + k4q)
        s, sd = s_end, sd_end
        a_last = k4v
        if x < 0.0:
            x = 0.0
            if v < 0.0:
                v = 0.0
        elif x > L:
            x = L
            if v > 0.0:
                v = 0.0
        p1 = pmin if p1 < pmin else (pmax if p1 > pmax else p1)
        p2 = pmin if p2 < pmin else (pmax if p2 > pmax else p2)
    return x, v, p1, p2, s, sd, a_last


def valve_state(m):
    return m._x, m._v, m._p1, m._p2, m._xs, m._vs, m._a_last


def pump_state(m):
    return m._x, m._v, m._pa, m._pb, m._w


def pneumatic_state(m):
    return m._x, m._v, m._p1, m._p2, m._s, m._sd, m._a_last


def commands(rng: np.random.Generator, n: int, lo: float, hi: float, hold: int = 60) -> list[float]:
    """Held random levels (full range and beyond, so the actuator saturates and the piston hits its stops)."""
    out: list[float] = []
    while len(out) < n:
        out += [float(rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo)))] * int(rng.integers(1, hold))
    return out[:n]


CASES = [
    # (model factory, reference step, state, command range, ticks)
    pytest.param(lambda: ValveCylinderModel(ValveCylinderParams(seed=3)), valve_reference_step, valve_state,
                 (-10.0, 10.0), 1500, id="valve"),
    pytest.param(lambda: ValveCylinderModel(ValveCylinderParams(seed=4, supply_pressure_pa=2e6, stroke_m=0.02,
                                                                coulomb_friction_n=0.0)),
                 valve_reference_step, valve_state, (-10.0, 10.0), 800, id="valve-short-stroke-low-supply"),
    pytest.param(lambda: PumpCylinderModel(PumpCylinderParams(seed=5)), pump_reference_step, pump_state,
                 (-10.0, 10.0), 800, id="pump"),
    # near an end stop with a low relief setting: the piston runs into the stops, the relief
    # valves open on the pushing side and the make-up valves on the other
    pytest.param(lambda: PumpCylinderModel(PumpCylinderParams(seed=6, relief_pressure_pa=2.2e6, relief_override_pa=2e5,
                                                              spring_stiffness_n_m=1e6, load_force_n=0.0,
                                                              initial_position_m=2.8e-3)),
                 pump_reference_step, pump_state, (-10.0, 10.0), 1500, id="pump-stops-relief-make-up"),
    pytest.param(lambda: PneumaticCylinderModel(PneumaticCylinderParams(seed=7)), pneumatic_reference_step,
                 pneumatic_state, (0.0, 10.0), 1500, id="pneumatic"),
]


@pytest.mark.parametrize("make, reference, state, limits, ticks", CASES)
def test_step_equals_the_rk4_step_on_the_rhs_bit_for_bit(make, reference, state, limits, ticks):
    model = make()
    rng = np.random.default_rng(11)
    visited = set()
    if isinstance(model, PumpCylinderModel):  # slow: full speed into a stop and back, then held levels
        program = [limits[1]] * 300 + [limits[0]] * 300 + commands(rng, ticks - 600, *limits, hold=400)
    else:
        program = commands(rng, ticks, *limits)
    for k, u in enumerate(program):
        before = copy.deepcopy(model)
        model.step(u, DT)
        n = model._substeps_last
        expected = reference(before, model._u, n)
        assert bits(*state(model)) == bits(*expected), f"tick {k}, command {u!r}, {n} sub-steps"
        visited.add(n)
    assert len(visited) >= 1


@pytest.mark.parametrize("make, reference, state, limits, ticks", CASES)
def test_acceleration_and_readings_equal_the_rhs_and_the_sensor_functions(make, reference, state, limits, ticks):
    model = make()
    twin = make()
    rng = np.random.default_rng(12)
    p = model.params
    for u in commands(rng, min(ticks, 600), *limits):
        model.step(u, DT)
        twin.step(u, DT)
        if isinstance(model, PneumaticCylinderModel):
            m, mdot = model._mass(model._t)
            rhs_a = model._rhs(model._x, model._v, model._p1, model._p2, model._s, m, mdot)[1]
        elif isinstance(model, PumpCylinderModel):
            rhs_a = model._rhs(model._x, model._v, model._pa, model._pb, model._w)[1]
        else:
            rhs_a = model._rhs(model._x, model._v, model._p1, model._p2, model._xs)[1]
        assert bits(model._acceleration()) == bits(rhs_a)
        # measure() is measure_values() as an array, and both are the reference readings
        # (the three models draw the same noise from equal generators)
        expected = reference_readings(copy.deepcopy(model), rhs_a)
        values = model.measure_values()
        array = twin.measure()
        assert isinstance(values, list) and isinstance(array, np.ndarray) and array.dtype == np.float64
        assert bits(*values) == bits(*array.tolist()) == bits(*expected)


def pneumatic_reference_rhs(model: PneumaticCylinderModel):
    """The pneumatic right-hand side with its flux() helper, as it was before the edges were written out."""
    p = model.params
    A1, A2 = p.piston_area_1_m2, p.piston_area_2_m2
    Ar_pa = (A1 - A2) * p.atmospheric_pressure_pa
    V01, V02, L = p.dead_volume_1_m3, p.dead_volume_2_m3, p.stroke_m
    Fc, Fs = p.coulomb_friction_n, p.static_friction_n
    dF = Fs - Fc
    inv_vs = 1.0 / p.stribeck_velocity_m_s
    inv_ve = 1.0 / p.friction_smoothing_velocity_m_s
    bv = p.viscous_friction_n_s_m
    gsin = 9.80665 * math.sin(p.inclination_rad)
    Ps, Pa = model._ps, model._pa
    b, rl = p.critical_pressure_ratio, p.laminar_pressure_ratio
    inv_1b = 1.0 / (1.0 - b)
    tl = (rl - b) * inv_1b
    phil_slope = math.sqrt(1.0 - tl * tl) / (1.0 - rl)
    Ke = model._flux
    d = p.valve_underlap
    inv_1d = 1.0 / (1.0 + d)
    nrt, n = model._nrt, p.polytropic_index

    def flux(pu, pd):
        r = pd / pu
        if r <= b:
            return pu
        if r <= rl:
            t = (r - b) * inv_1b
            return pu * math.sqrt(1.0 - t * t)
        return phil_slope * (pu - pd)

    def rhs(x, v, p1, p2, s, m, mdot):
        if s > 1.0:
            s = 1.0
        elif s < -1.0:
            s = -1.0
        oa = (s + d) * inv_1d
        ob = (d - s) * inv_1d
        m1 = 0.0
        m2 = 0.0
        if oa > 0.0:
            if oa > 1.0:
                oa = 1.0
            m1 += oa * (flux(Ps, p1) if Ps >= p1 else -flux(p1, Ps))
            m2 -= oa * (flux(p2, Pa) if p2 >= Pa else -flux(Pa, p2))
        if ob > 0.0:
            if ob > 1.0:
                ob = 1.0
            m1 -= ob * (flux(p1, Pa) if p1 >= Pa else -flux(Pa, p1))
            m2 += ob * (flux(Ps, p2) if Ps >= p2 else -flux(p2, Ps))
        ff = (Fc + dF * math.exp(-(v * inv_vs) ** 2)) * math.tanh(v * inv_ve) + bv * v
        a = (p1 * A1 - p2 * A2 - Ar_pa - ff - mdot * v) / m - gsin
        if x <= 0.0:
            xc = 0.0
            if a < 0.0:
                a = 0.0
        elif x >= L:
            xc = L
            if a > 0.0:
                a = 0.0
        else:
            xc = x
        V1 = V01 + A1 * xc
        V2 = V02 + A2 * (L - xc)
        dp1 = (nrt * Ke * m1 - n * p1 * A1 * v) / V1
        dp2 = (nrt * Ke * m2 + n * p2 * A2 * v) / V2
        return v, a, dp1, dp2

    return rhs


def test_the_pneumatic_rhs_is_its_openings_then_rhs_open_and_the_flux_law():
    model = PneumaticCylinderModel(PneumaticCylinderParams(seed=1, valve_underlap=0.05))
    reference = pneumatic_reference_rhs(model)
    rng = np.random.default_rng(2)
    for _ in range(3000):
        x = float(rng.uniform(-0.1, 1.1))
        v = float(rng.normal(0.0, 0.5))
        p1, p2 = (float(q) for q in rng.uniform(0.5e5, 8e5, 2))  # both sides of Pa and PS: back-flows
        s = float(rng.uniform(-1.5, 1.5))
        m, mdot = float(rng.uniform(12.0, 20.0)), float(rng.choice([0.0, 0.5]))
        oa, ob = model._openings(s)
        d = model.params.valve_underlap
        sc = min(max(s, -1.0), 1.0)
        assert bits(oa, ob) == bits(min((sc + d) * (1.0 / (1.0 + d)), 1.0), min((d - sc) * (1.0 / (1.0 + d)), 1.0))
        expected = reference(x, v, p1, p2, s, m, mdot)
        assert bits(*model._rhs(x, v, p1, p2, s, m, mdot)) == bits(*expected)
        assert bits(*model._rhs_open(x, v, p1, p2, oa, ob, m, mdot)) == bits(*expected)


def test_the_payload_and_mass_follow_the_parameters():
    model = PneumaticCylinderModel(PneumaticCylinderParams(seed=1))
    p = model.params
    for t in np.linspace(-1.0, 30.0, 311).tolist():
        assert bits(model._payload(t)) == bits(p.payload_kg(t))
        m, mdot = model._mass(t)
        assert bits(m) == bits(p.piston_rod_mass_kg + p.payload_kg(t))


# ------------------------------------------------------------------- the fault layer
def test_fault_layer_measure_values_is_measure_as_floats_with_and_without_faults():
    a = FaultLayer(ValveCylinderModel(ValveCylinderParams(seed=9)))
    b = FaultLayer(ValveCylinderModel(ValveCylinderParams(seed=9)))
    for k in range(300):
        if k == 100:
            for layer in (a, b):
                layer.set_fault("sensor_bias", "p1_pa", 1e5)
                layer.set_fault("sensor_noise", "x_m", 1e-4)
                layer.set_fault("sensor_stuck", "v_m_s")
        if k == 200:
            for layer in (a, b):
                layer.set_fault("sensor_dropout", "a_m_s2")
        values = a.measure_values()
        array = b.measure()
        assert isinstance(values, list)
        assert bits(*values) == bits(*array.tolist())
        u = 2.0 * math.sin(0.01 * k)
        a.step(u, DT)
        b.step(u, DT)


# ------------------------------------------------------------------- trajectories
def test_reference_sample_is_still_a_frozen_dataclass():
    r = ReferenceSample(1.0, 2.0, 3.0, 4.0)
    assert dataclasses.is_dataclass(r)
    assert r == ReferenceSample(xd=1.0, xd_dot=2.0, xd_ddot=3.0, xd_dddot=4.0)
    assert dataclasses.astuple(r) == (1.0, 2.0, 3.0, 4.0)
    assert dataclasses.replace(r, xd=5.0).xd == 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.xd = 0.0  # type: ignore[misc]
    assert hash(r) == hash(ReferenceSample(1.0, 2.0, 3.0, 4.0))


def test_sine_equals_its_formula_bit_for_bit():
    traj = Sine(amplitude_m=0.1, frequency_hz=0.5, offset_m=0.01, phase_rad=0.3)
    w = 2.0 * math.pi * 0.5
    a = 0.1
    for k in range(5000):
        t = k * DT
        arg = w * t + 0.3
        s, c = math.sin(arg), math.cos(arg)
        r = traj.evaluate(t)
        assert bits(r.xd, r.xd_dot, r.xd_ddot, r.xd_dddot) == bits(
            0.01 + a * s, a * w * c, -a * w * w * s, -a * w * w * w * c)


@pytest.mark.parametrize("steps, rise", [
    ([(5.0, 1e-4), (15.0, 5e-5), (25.0, 1e-5)], 1.0),
    ([(0.5, -0.2), (0.9, 0.3), (0.9, -0.05), (3.0, 0.1)], 0.7),  # overlapping and equal start times
])
def test_s_curve_steps_equal_the_sum_of_quintics_bit_for_bit(steps, rise):
    traj = SCurveSteps(0.02, steps, rise)
    for k in range(0, 32000, 7):
        t = k * DT
        x = 0.02
        v = a = j = 0.0
        for t0, delta in sorted(steps, key=lambda s: s[0]):
            if t < t0:
                break
            p, dv, da, dj = _quintic(delta, t0, rise, t)
            x += p
            v += dv
            a += da
            j += dj
        r = traj.evaluate(t)
        assert bits(r.xd, r.xd_dot, r.xd_ddot, r.xd_dddot) == bits(x, v, a, j), t


@pytest.mark.parametrize("start, end, t0, duration", [(0.0, 0.5, 0.0, 1.0), (-0.0, -0.3, 0.5, 0.7), (0.2, 0.2, 1.0, 0.3)])
def test_fifth_order_move_equals_start_plus_quintic_bit_for_bit(start, end, t0, duration):
    traj = FifthOrderMove(start, end, t0, duration)
    for k in range(0, 2500, 3):
        t = k * DT
        p, v, a, j = _quintic(end - start, t0, duration, t)
        r = traj.evaluate(t)
        assert bits(r.xd, r.xd_dot, r.xd_ddot, r.xd_dddot) == bits(start + p, v, a, j), t


# ------------------------------------------------------------------- the event scheduler
def test_next_time_s_says_when_due_would_act():
    layer = FaultLayer(ValveCylinderModel(ValveCylinderParams(seed=1)))
    events = [
        {"time_s": 0.0035, "fault": "sensor_stuck", "signal": "p1_pa", "duration_s": 0.002},
        {"time_s": 0.004, "set": {"external_force_n": 100.0}},
        {"time_s": 0.0101, "clear": "all"},
    ]
    probe = EventScheduler(events, FaultLayer(ValveCylinderModel(ValveCylinderParams(seed=1))))
    scheduler = EventScheduler(events, layer)
    assert scheduler.next_time_s() == 0.0035
    for k in range(20):
        t = k * DT
        quiet = t + TIME_TOLERANCE_S < scheduler.next_time_s()
        records = probe.due(k, t)
        assert quiet == (records == []), k
        if not quiet:
            scheduler.due(k, t)
    assert scheduler.next_time_s() == math.inf
    assert scheduler.history == probe.history
