"""The compiled ticks of the adaptive laws are their Python source, bit for bit (eh_msgs_util.jit).

For each law with a kernel tick (``asmc``: Guan & Pan 2008; ``fat-amssc``: Huang & Tsai
2008) one fixed sequence of ticks is traced for several configurations, each with
noisy readings, live changes of gains and rates, adaptation switched off (and on
again), commands driven past both limits and a non-finite command refused. It runs in
this process, where the kernels are compiled, and in a subprocess with EH_BENCH_JIT=0,
where they are the plain Python functions. Every tick's command, diagnostics and
estimates must be the same floats.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

from eh_controllers.laws import guan2008_asmc, huang2008_fat_amssc
from eh_controllers.registry import make_law
from eh_controllers.trajectories import ReferenceSample
from eh_msgs_util import jit
from kernels import assert_same_rows, uncompiled_trace

DT = 1e-3
TICKS = 1500


def asmc_signals(ref: ReferenceSample, k: int, rng) -> dict:
    push = (0.05 if k < 810 else -0.1) if 800 <= k < 820 else 0.0   # the opening past both limits
    return {"x_m": ref.xd + push + rng.normal(0.0, 1e-4), "v_m_s": ref.xd_dot + rng.normal(0.0, 1e-3),
            "a_m_s2": ref.xd_ddot + rng.normal(0.0, 0.1), "p1_pa": 5e6 + rng.normal(0.0, 1e5),
            "p2_pa": 4e6 + rng.normal(0.0, 1e5), "ps_pa": 1e7, "pr_pa": 1e5}


def fat_amssc_signals(ref: ReferenceSample, k: int, rng) -> dict:
    push = 0.3 if 200 <= k < 220 else (-0.3 if 300 <= k < 320 else 0.0)   # u past both limits
    return {"x_m": ref.xd + push + rng.normal(0.0, 1e-4), "v_m_s": ref.xd_dot + rng.normal(0.0, 1e-3)}


#: law -> (module with the kernel, configurations, readings, live changes by tick, readings it must refuse,
#:         the command's limits, its diagnostics)
LAWS = {
    "asmc": (
        guan2008_asmc,
        ({}, {"integral_rule": "rectangle", "prediction": "none", "direction_switch": "previous_command",
              "jerk_estimate": "reference"},
         {"valve_inverse_hz": 80.0, "measurement_lag_s": 5e-4, "valve_lag_s": 1e-3, "adapt_when_saturated": True}),
        asmc_signals,
        {500: {"lambda_per_s": 30.0}, 1200: {"adaptation": False}},
        {"x_m": math.nan},
        (-10.0, 10.0),
        lambda law: (law.last_z, law.last_opening),
    ),
    "fat-amssc": (
        huang2008_fat_amssc,
        ({}, {"k1_per_s": 1000.0, "k2_per_s": 100.0, "k3_per_s": 2.0, "c_gain": 1.0, "q_f": 100.0},
         {"fourier_terms": 9, "q_f": 0.5, **{f"initial_weights_{w}": (1.0,) + (0.0,) * 8 for w in "fg3"}}),
        fat_amssc_signals,
        {500: {"k1_per_s": 700.0, "q_f": 3.0, "sigma_3": 0.2, "output_gain_v": 2.0}, 900: {"adaptation": False},
         1100: {"adaptation": True}},
        {"x_m": 1e308, "v_m_s": -1e308},
        (0.0, 10.0),
        lambda law: (law.x3, law.last_u, *law.last_s),
    ),
}


def trace(name: str) -> dict:
    _module, configurations, readings, changes, refused_readings, _limits, diagnostics = LAWS[name]
    rng = np.random.default_rng(7)
    rows, refused = [], []
    for overrides in configurations:
        law = make_law(name, overrides)
        for k in range(TICKS):
            t = k * DT
            if k in changes:
                law.update_parameters(changes[k])
            ref = ReferenceSample(0.05 * math.sin(2.0 * t), 0.1 * math.cos(2.0 * t), -0.2 * math.sin(2.0 * t),
                                  -0.4 * math.cos(2.0 * t))
            signals = readings(ref, k, rng)
            command = law.update(t, signals, ref, DT)
            rows.append([float(v).hex() for v in (command, *diagnostics(law), *law.estimate_values())])
        before = law.estimate_values()
        try:
            law.update(2.0, {**signals, **refused_readings}, ref, DT)
        except ValueError:
            refused.append(law.estimate_values() == before)
    return {"compiled": jit.COMPILED, "rows": rows, "refused": refused}


@pytest.mark.skipif(not jit.COMPILED, reason="kernels not compiled in this process (numba missing or EH_BENCH_JIT=0)")
@pytest.mark.parametrize("name", sorted(LAWS))
def test_compiled_tick_equals_the_python_source_bit_for_bit(name):
    module, configurations, *_, (lo, hi), _ = LAWS[name]
    assert hasattr(module._tick, "py_func"), "the tick is not a compiled kernel in this process"
    compiled = trace(name)
    python = uncompiled_trace(__file__, name)
    assert compiled["refused"] == python["refused"] == [True] * len(configurations)
    commands = [float.fromhex(row[0]) for row in compiled["rows"]]
    assert lo in commands and hi in commands and any(lo < c < hi for c in commands)
    assert_same_rows(compiled, python, TICKS * len(configurations))


if __name__ == "__main__":  # the uncompiled side, run by the test in a subprocess
    json.dump(trace(sys.argv[1]), sys.stdout)



WARM_UP = """
import sys
from eh_controllers.controller_tick import warm_up
from eh_controllers.registry import make_law
from eh_controllers.trajectories import trajectory_from_mapping
from eh_controllers.laws import guan2008_asmc, huang2008_fat_amssc
module = {"asmc": guan2008_asmc, "fat-amssc": huang2008_fat_amssc}[sys.argv[1]]
law = make_law(sys.argv[1])
before = law.estimate_values()
assert not module._tick.signatures
warm_up(law, trajectory_from_mapping({"type": "constant", "value_m": 0.0}))
print(bool(module._tick.signatures), law.estimate_values() == before)
"""


@pytest.mark.skipif(not jit.COMPILED, reason="kernels not compiled in this process (numba missing or EH_BENCH_JIT=0)")
@pytest.mark.parametrize("name", sorted(LAWS))
def test_warm_up_loads_the_compiled_tick_and_leaves_the_law_untouched(name):
    """What the controller node does at start-up, in a process of its own where nothing has called the tick yet."""
    import subprocess

    done = subprocess.run([sys.executable, "-c", WARM_UP, name], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "True"]
