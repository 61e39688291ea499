"""The compiled valve-cylinder kernels give the pure-Python results bit for bit (eh_msgs_util.jit).

One fixed run, with velocity reversals, stick-slip at creep speed, end-stop contact,
out-of-range and NaN commands, a longer tick and a parameter change mid-run (physics
and instruments), is traced here with the kernels compiled by numba and in a
subprocess with ``EH_BENCH_JIT=0`` (the same source run by CPython); every tick's
``truth_values()`` and ``measure_values()`` must be the same floats.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from eh_msgs_util import jit
from eh_plant_sim.models.valve_cylinder import ValveCylinderModel, ValveCylinderParams

TICKS = 2600
CHANGE_TICK = 1400  # while the piston is pinned at the +stop
CHANGES = {"supply_pressure_pa": 5.0e6, "static_friction_n": 80.0, "bristle_stiffness_n_m": 3.0e6,
           "valve_bandwidth_hz": 60.0, "signal_lowpass_hz": 100.0, "adc_bits": 10,
           "velocity_noise_std_m_s": 1.0e-3}


def command(k: int, rng: np.random.Generator) -> float:
    """Sine (reversals), creep (stick-slip), full command into the +stop and out, then chatter."""
    t = k * 1e-3
    if k < 800:
        return 3.0 * math.sin(2.0 * math.pi * 2.5 * t)
    if k < 1000:
        return 0.05 * math.cos(math.pi * (t - 0.8) / 0.2)
    if k < 1600:
        return 10.0
    if k < 1700:
        return -10.0
    if rng.random() < 0.02:
        return float(rng.choice([math.nan, 25.0, -25.0]))
    return float(rng.uniform(-4.0, 4.0))


def trace() -> dict:
    """Every tick's truth and readings as float.hex strings, and which form ran."""
    model = ValveCylinderModel(ValveCylinderParams(seed=11))
    rng = np.random.default_rng(5)
    rows, contact = [], 0
    for k in range(TICKS):
        if k == CHANGE_TICK:
            model.update_parameters(CHANGES)
        truth = model.truth_values().tolist()
        rows.append([v.hex() for v in truth + model.measure_values()])
        contact += model.true_state()["end_stop_contact"] != 0.0
        model.step(command(k, rng), 5e-3 if k == 2000 else 1e-3)
    final = {name: float(value).hex() for name, value in model.true_state().items()}
    return {"compiled": jit.COMPILED, "rows": rows, "final": final, "contact_ticks": contact}


@pytest.fixture(scope="module")
def pure_python_trace() -> dict:
    env = dict(os.environ, **{jit.JIT_ENV: "0"})
    here = Path(__file__).resolve().parent
    code = (f"import json, sys; sys.path.insert(0, {str(here)!r}); "
            "import test_compiled_valve_cylinder as t; print(json.dumps(t.trace()))")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_compiled_kernels_equal_pure_python_bit_for_bit(pure_python_trace):
    if not jit.COMPILED:
        pytest.skip("numba is not installed (or EH_BENCH_JIT=0): only the pure-Python form runs here")
    compiled = trace()
    pure = pure_python_trace
    assert compiled["compiled"] and not pure["compiled"]
    assert compiled["contact_ticks"] > 300  # the run did rest on the stop
    assert len(compiled["rows"]) == len(pure["rows"]) == TICKS
    for k, (a, b) in enumerate(zip(compiled["rows"], pure["rows"])):
        assert a == b, f"tick {k}: compiled {a} != pure Python {b}"
    assert compiled["final"] == pure["final"]


def test_the_run_goes_through_stick_slip_and_the_stop():
    """The traced run exercises what it claims to (checked on the form this process runs)."""
    model = ValveCylinderModel(ValveCylinderParams(seed=11))
    rng = np.random.default_rng(5)
    v, x = [], []
    for k in range(1600):
        model.step(command(k, rng), 1e-3)
        state = model.true_state()
        v.append(state["v_m_s"])
        x.append(state["x_m"])
    v, x = np.array(v), np.array(x)
    assert np.count_nonzero(np.diff(np.sign(v[1:800]))) >= 3  # reversals of the sine
    creep = v[850:1000]
    assert np.max(np.abs(creep)) < 0.01 and np.count_nonzero(np.diff(np.sign(creep))) > 2  # stick-slip
    assert np.all(x[CHANGE_TICK - 100:] == model.params.stroke_m / 2.0)  # pinned at the +stop at the change
