"""Tests of the generic PID law (eh_controllers.laws.pid) and its pump-bench preset."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eh_controllers.laws.base import ReferenceSample
from eh_controllers.laws.pid import PidLaw, PidParams
from eh_controllers.registry import controller_spec, make_law

DT = 1e-3


def ref(xd: float) -> ReferenceSample:
    return ReferenceSample(xd, 0.0, 0.0, 0.0)


def law(**kw) -> PidLaw:
    return PidLaw(PidParams(**kw))


def test_proportional_integral_and_derivative_terms():
    pid = law(kp_per_m=2.0, ki_per_m_s=10.0, kd_s_per_m=0.5, derivative_filter_s=0.0,
              command_limits=(-1e9, 1e9), antiwindup_tracking_s=0.0)
    # first tick: P only (integral starts at 0, no derivative before a second sample)
    assert pid.update(0.0, {"x_m": 0.0}, ref(1.0), DT) == pytest.approx(2.0)
    # second tick, same error: P + I (one tick of ki e) + D (no change)
    assert pid.update(DT, {"x_m": 0.0}, ref(1.0), DT) == pytest.approx(2.0 + 10.0 * DT * 1.0)
    # error drops to 0.5: P + I(2 ticks of 1.0) + D = kd * de/dt (raw difference, Tf = 0)
    u = pid.update(2 * DT, {"x_m": 0.5}, ref(1.0), DT)
    assert u == pytest.approx(1.0 + 10.0 * DT * 2 + 0.5 * (-0.5) / DT)


def test_derivative_filter_is_backward_euler_of_kd_s_over_1_plus_tf_s():
    tf, kd = 0.01, 3.0
    pid = law(kd_s_per_m=kd, derivative_filter_s=tf, command_limits=(-1e9, 1e9))
    # ramp error e = -x with x = r t: D -> kd r (1 - (tf/(tf+dt))^k)
    r = 0.2
    outs = [pid.update(k * DT, {"x_m": -r * k * DT}, ref(0.0), DT) for k in range(200)]
    a = tf / (tf + DT)
    expected = [0.0] + [kd * r * (1 - a**k) for k in range(1, 200)]
    np.testing.assert_allclose(outs, expected, rtol=1e-9, atol=1e-12)
    assert outs[-1] == pytest.approx(kd * r, rel=1e-3)


def test_derivative_on_measurement_has_no_kick_on_reference_steps():
    on_error = law(kp_per_m=0.0, kd_s_per_m=1.0, derivative_filter_s=0.0, command_limits=(-1e9, 1e9))
    on_meas = law(kp_per_m=0.0, kd_s_per_m=1.0, derivative_filter_s=0.0, command_limits=(-1e9, 1e9),
                  derivative_on="measurement")
    for pid in (on_error, on_meas):
        pid.update(0.0, {"x_m": 0.0}, ref(0.0), DT)
    assert on_error.update(DT, {"x_m": 0.0}, ref(1e-3), DT) == pytest.approx(1.0)  # kick of kd de/dt
    assert on_meas.update(DT, {"x_m": 0.0}, ref(1e-3), DT) == 0.0


@pytest.mark.parametrize("tt", [0.0, 0.02])
def test_anti_windup_limits_the_integral_while_saturated(tt):
    limits = (-1.0, 1.0)
    free = law(kp_per_m=0.0, ki_per_m_s=100.0, command_limits=(-1e9, 1e9))
    guarded = law(kp_per_m=0.0, ki_per_m_s=100.0, command_limits=limits, antiwindup_tracking_s=tt)
    for k in range(1000):  # 1 s of a large error: the free integral winds up to 100
        free.update(k * DT, {"x_m": 0.0}, ref(1.0), DT)
        u = guarded.update(k * DT, {"x_m": 0.0}, ref(1.0), DT)
        assert limits[0] <= u <= limits[1]
    assert free.last_terms[1] == pytest.approx(100.0, rel=1e-9)
    assert guarded.last_terms[1] < 3.0  # held near the limit, not wound up
    # error reverses: the guarded output leaves saturation within a few ticks, the free one would not
    for k in range(20):
        u = guarded.update(1.0 + k * DT, {"x_m": 2.0}, ref(1.0), DT)
    assert u < 1.0


def test_output_offset_and_limits_from_config():
    pid = law(kp_per_m=1.0, output_offset=1.5, command_name="valve_voltage_V", command_limits=(-2.0, 2.0))
    assert pid.command_name == "valve_voltage_V" and pid.command_limits == (-2.0, 2.0)
    assert pid.required_signals == ("x_m",)
    assert pid.update(0.0, {"x_m": 0.0}, ref(0.0), DT) == 1.5
    assert pid.update(DT, {"x_m": 0.0}, ref(10.0), DT) == 2.0


def test_reset_restores_the_initial_state():
    pid = law(kp_per_m=1.0, ki_per_m_s=1.0, kd_s_per_m=0.1)
    first = [pid.update(k * DT, {"x_m": 0.01 * k}, ref(1.0), DT) for k in range(5)]
    pid.reset()
    again = [pid.update(k * DT, {"x_m": 0.01 * k}, ref(1.0), DT) for k in range(5)]
    assert first == again


def test_from_mapping_rejects_unknown_names_and_bad_signals():
    with pytest.raises(ValueError, match="did you mean 'kp_per_m'"):
        PidParams.from_mapping({"kp_per_mm": 1.0})
    pid = law()
    with pytest.raises(ValueError, match="x_m"):
        pid.update(0.0, {}, ref(0.0), DT)
    with pytest.raises(ValueError, match="non-finite"):
        pid.update(0.0, {"x_m": math.inf}, ref(0.0), DT)


def test_registry_pid_is_the_pump_bench_preset():
    spec = controller_spec("pid")
    assert spec.bench == "pump_cylinder" and spec.law == "pid"
    pid = make_law("pid")
    assert isinstance(pid, PidLaw)
    assert pid.command_name == "motor_command_V" and pid.command_limits == (-10.0, 10.0)
    assert pid.estimates() == {} and pid.describe()["parameters"]["kp_per_m"] > 0.0
    # the same class on another bench's command, from overrides only
    other = make_law("pid", {"command_name": "valve_voltage_V", "command_limits": [-10.0, 10.0]})
    assert other.command_name == "valve_voltage_V"
