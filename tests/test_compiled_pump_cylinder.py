"""The compiled pump-cylinder kernels give the pure-Python results bit for bit (eh_msgs_util.jit).

One fixed run (slow reversals through the seal's pre-sliding range, a parameter change
mid-run, both end stops, a NaN command, ticks of other lengths; the rolling preset with
its disturbance and the sensor noise on) is traced here, with the kernels compiled, and
in a subprocess with ``EH_BENCH_JIT=0``, where they are the plain Python functions.
Every tick's ``truth_values()`` and ``measure_values()`` must be the same floats.
"""

from __future__ import annotations

import json
import math

import pytest

from eh_msgs_util import jit
from kernels import assert_same_rows, uncompiled_trace

HOLDING_V = 1.7734862616952944  # the preset's holding command (238 r/min through the dead-zone)


def trace() -> dict:
    """The run, as hex floats per tick: truth, readings, sub-step count."""
    from eh_plant_sim.models.pump_cylinder import PumpCylinderModel, PumpCylinderParams
    from eh_plant_sim.presets import PRESETS

    model = PumpCylinderModel(PumpCylinderParams.from_mapping({**PRESETS.load("wang2022_rolling"), "seed": 3}))
    rows = []

    def tick(command: float, dt: float = 1e-3) -> None:
        readings = model.measure_values()
        truth = model.truth_values().tolist()
        model.step(command, dt)
        rows.append([float.hex(v) for v in truth + readings + [model.time_s]]
                    + [int(model.true_state()["substeps_last_step"])])

    for k in range(400):  # two slow reversals: the seal slides, pre-slides, slides back
        tick(HOLDING_V + 0.8 * math.sin(2 * math.pi * 2.0 * k * 1e-3))
    model.update_parameters({"stroke_m": 2e-4, "coulomb_friction_n": 1200.0, "entry_thickness_force_std_n": 800.0,
                             "roll_eccentricity_phase_rad": 1.0, "observer_bandwidth_hz": 30.0})
    for _ in range(250):  # full speed into the upper stop (+100 um) and held there
        tick(10.0)
    for _ in range(5):
        tick(math.nan)
    tick(-10.0, 2e-3)
    tick(-10.0, 5e-4)
    for _ in range(250):  # the lower stop
        tick(-10.0)
    for k in range(100):
        tick(HOLDING_V + 0.5 * math.sin(2 * math.pi * 5.0 * k * 1e-3))
    return {"compiled": jit.COMPILED, "rows": rows}


@pytest.mark.skipif(not jit.COMPILED, reason="numba is not installed (or EH_BENCH_JIT=0): nothing to compare")
def test_compiled_kernels_equal_pure_python_bit_for_bit():
    compiled = trace()
    pure = uncompiled_trace(__file__)
    # the run did what it says: both stops reached, the seal reversed (truth: x at index 0, z at 8)
    x = [float.fromhex(r[0]) for r in compiled["rows"]]
    z = [float.fromhex(r[8]) for r in compiled["rows"]]
    assert max(x) == 1e-4 and min(x) == -1e-4
    assert max(z) > 1e-5 and min(z) < -1e-5
    assert_same_rows(compiled, pure, 1007)


if __name__ == "__main__":  # the pure-Python side, run by the test in a subprocess
    print(json.dumps(trace()))
