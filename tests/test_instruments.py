"""The rig's measurement chain (eh_plant_sim.instruments) against closed-form references."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from eh_plant_sim.instruments import DataAcquisition, DerivedChannel, Transducer, observer_gains

DT = 1e-3


def chain(transducers, derived=(), names=None, seed=0):
    names = names or tuple(t.name for t in (*transducers, *derived))
    return DataAcquisition(names, transducers, derived, dt_s=DT, seed=seed)


def test_an_adc_rounds_to_its_codes_and_clips_at_both_ends_of_its_range():
    daq = chain([Transducer.adc("p_pa", 0, 0.0, 1.0e7, 12)])
    lsb = 1.0e7 / 4096
    for value, expected in ((3.0e6, round(3.0e6 / lsb) * lsb), (1.2345e6, round(1.2345e6 / lsb) * lsb),
                            (-5.0e5, 0.0), (2.0e7, 4095 * lsb)):
        daq.reset()
        assert daq.sample(np.array([value])) == [pytest.approx(expected, abs=1e-9)]


def test_an_encoder_counts_without_a_range():
    daq = chain([Transducer.encoder("x_m", 0, 5e-6)])
    for value in (0.0, 1.2e-5, -7.6e-5, 3.21):
        daq.reset()
        (reading,) = daq.sample(np.array([value]))
        assert reading == pytest.approx(round(value / 5e-6) * 5e-6, abs=1e-15)
        assert abs(reading - value) <= 2.5e-6 + 1e-15


def test_a_nan_or_huge_truth_passes_through_the_quantiser_without_an_error():
    daq = chain([Transducer.encoder("x_m", 0, 1e-7)])
    assert math.isnan(daq.sample(np.array([math.nan]))[0])
    daq.reset()
    assert daq.sample(np.array([1e300]))[0] == pytest.approx(1e300, rel=1e-12)


def test_the_transducer_lag_is_the_analog_filter_exactly_for_a_signal_linear_between_ticks():
    """A ramp from rest through the analog lag: y(t) = r (t - tau (1 - exp(-t/tau))), lagging by tau."""
    corner, rate = 250.0, 0.3
    tau = 1.0 / (2.0 * math.pi * corner)
    daq = chain([Transducer("x_m", 0, bandwidth_hz=corner)])
    readings = [daq.sample(np.array([rate * k * DT]))[0] for k in range(60)]
    expected = [rate * (t - tau * (1.0 - math.exp(-t / tau))) for t in (k * DT for k in range(60))]
    assert readings == pytest.approx(expected, rel=1e-9, abs=1e-15)
    assert rate * 59 * DT - readings[-1] == pytest.approx(rate * tau, rel=1e-6)


def test_the_daq_lowpass_filters_after_the_quantiser():
    lsb = 1e-3
    daq = chain([Transducer("x_m", 0, lsb=lsb, lowpass_hz=10.0)])
    daq.sample(np.array([0.0]))
    alpha = 1.0 - math.exp(-2.0 * math.pi * 10.0 * DT)
    y = 0.0
    for _ in range(30):
        (reading,) = daq.sample(np.array([0.0104]))  # quantised to 0.010 before the filter
        y += alpha * (0.010 - y)
        assert reading == pytest.approx(y, rel=1e-12)


def test_a_backward_difference_of_a_ramp_is_its_slope_after_the_first_sample():
    daq = chain([Transducer("x_m", 0)], [DerivedChannel("v_m_s", "x_m", "difference", 1)])
    slope = 0.25
    out = [daq.sample(np.array([slope * k * DT])) for k in range(10)]
    assert out[0][1] == 0.0  # nothing to difference yet
    assert [v for _, v in out[1:]] == pytest.approx([slope] * 9, rel=1e-9)


def test_a_difference_of_a_difference_is_the_acceleration_of_a_parabola():
    daq = chain([Transducer("x_m", 0)], [DerivedChannel("v_m_s", "x_m", "difference", 1),
                                         DerivedChannel("a_m_s2", "v_m_s", "difference", 2)])
    acceleration = 3.0
    out = [daq.sample(np.array([0.5 * acceleration * (k * DT) ** 2])) for k in range(10)]
    assert [a for *_, a in out[3:]] == pytest.approx([acceleration] * 7, rel=1e-6)


def _error_matrix(bandwidth_hz):
    k = np.array(observer_gains(bandwidth_hz, DT)).reshape(3, 1)
    transition = np.array([[1.0, DT, 0.5 * DT * DT], [0.0, 1.0, DT], [0.0, 0.0, 1.0]])
    return (np.eye(3) - k @ np.array([[1.0, 0.0, 0.0]])) @ transition, k


@pytest.mark.parametrize("bandwidth_hz", [5.0, 20.0, 80.0])
def test_the_observer_gains_place_its_three_error_poles_where_its_bandwidth_says(bandwidth_hz):
    matrix, _ = _error_matrix(bandwidth_hz)
    pole = math.exp(-2.0 * math.pi * bandwidth_hz * DT)
    # a triple pole: the characteristic polynomial is (z - p)^3
    assert np.poly(matrix)[1:] == pytest.approx(np.poly([pole] * 3)[1:], rel=1e-9, abs=1e-12)


def _observer(bandwidth_hz, noise_std=0.0, seed=0):
    return chain([Transducer("x_m", 0, noise_std=noise_std)],
                 [DerivedChannel("v_m_s", "x_m", "observer", 1, bandwidth_hz),
                  DerivedChannel("a_m_s2", "x_m", "observer", 2, bandwidth_hz)], seed=seed)


def test_the_observer_tracks_a_constant_acceleration_without_lag():
    daq = _observer(20.0)
    acceleration = 2.0
    for k in range(3000):
        t = k * DT
        _, v, a = daq.sample(np.array([0.1 + 0.3 * t + 0.5 * acceleration * t * t]))
    assert v == pytest.approx(0.3 + acceleration * t, rel=1e-9)
    assert a == pytest.approx(acceleration, rel=1e-9)


def test_the_observer_noise_matches_its_steady_state_covariance():
    """Velocity noise of the observer fed white position noise, against the discrete Lyapunov solution."""
    bandwidth, sigma = 20.0, 1e-6
    matrix, k = _error_matrix(bandwidth)
    # e+ = A e + K n (the estimate's response to measurement noise n): P = A P A' + K K' sigma^2
    covariance = np.zeros((3, 3))
    for _ in range(20000):
        covariance = matrix @ covariance @ matrix.T + (k @ k.T) * sigma**2
    daq = _observer(bandwidth, noise_std=sigma, seed=3)
    samples = np.array([daq.sample(np.array([0.0])) for _ in range(60000)])[2000:]
    for column in (1, 2):
        assert np.std(samples[:, column]) == pytest.approx(math.sqrt(covariance[column, column]), rel=0.05)


def test_one_seed_one_noise_sequence_and_another_seed_another():
    def readings(seed):
        daq = chain([Transducer("x_m", 0, noise_std=1.0)], seed=seed)
        return [daq.sample(np.array([0.0]))[0] for _ in range(600)]

    assert readings(7) == readings(7)
    assert readings(7) != readings(8)


def test_new_coefficients_keep_the_filter_state():
    daq = chain([Transducer("x_m", 0, lowpass_hz=5.0)])
    daq.sample(np.array([0.0]))
    for _ in range(20):
        before = daq.sample(np.array([1.0]))[0]
    daq.configure([Transducer("x_m", 0, lowpass_hz=50.0)])
    after = daq.sample(np.array([1.0]))[0]
    alpha = 1.0 - math.exp(-2.0 * math.pi * 50.0 * DT)
    assert after == pytest.approx(before + alpha * (1.0 - before), rel=1e-12)


@pytest.mark.parametrize(
    "transducers, derived, message",
    [
        ([Transducer("x_m", 0)], [], r"missing \['v_m_s'\]"),
        ([Transducer("x_m", 0), Transducer("v_m_s", 1, noise_std=-1.0)], [], "noise_std must be finite and >= 0"),
        ([Transducer("x_m", 0)], [DerivedChannel("v_m_s", "x_m", "guess", 1)], "method 'guess' is not one of"),
        ([Transducer("x_m", 0)], [DerivedChannel("v_m_s", "y_m", "difference", 1)], "computed from 'y_m'"),
        ([Transducer("x_m", 0)], [DerivedChannel("v_m_s", "x_m", "observer", 1, 0.0)], "bandwidth must be > 0"),
    ],
)
def test_a_chain_that_does_not_add_up_is_refused_naming_the_channel(transducers, derived, message):
    with pytest.raises(ValueError, match=message):
        DataAcquisition(("x_m", "v_m_s"), transducers, derived, dt_s=DT, seed=0)


_RUN_CHAIN = """
import json, math, numpy as np
from eh_msgs_util import jit
from eh_plant_sim.instruments import DataAcquisition, DerivedChannel, Transducer
daq = DataAcquisition(("x_m", "v_m_s", "a_m_s2", "p_pa"),
    [Transducer.encoder("x_m", 0, 1e-7, noise_std=5e-8), Transducer.adc("p_pa", 1, 0.0, 2.5e7, 16, noise_std=5e3, bandwidth_hz=300.0)],
    [DerivedChannel("v_m_s", "x_m", "observer", 1, 20.0), DerivedChannel("a_m_s2", "x_m", "observer", 2, 20.0)],
    dt_s=1e-3, seed=11)
out = []
for k in range(2000):
    t = k * 1e-3
    out.append([v.hex() for v in daq.sample(np.array([1e-4 * math.sin(3.0 * t), 5e6 + 1e5 * math.cos(7.0 * t)]))])
print(json.dumps({"compiled": jit.COMPILED, "readings": out}))
"""


def test_the_compiled_chain_reads_what_the_python_chain_reads_bit_for_bit():
    def run(jit):
        env = {**os.environ, "EH_BENCH_JIT": jit}
        done = subprocess.run([sys.executable, "-c", _RUN_CHAIN], env=env, capture_output=True, text=True,
                              check=True, timeout=300)
        return json.loads(done.stdout)

    compiled, plain = run("1"), run("0")
    assert compiled["compiled"] and not plain["compiled"]
    assert compiled["readings"] == plain["readings"]
