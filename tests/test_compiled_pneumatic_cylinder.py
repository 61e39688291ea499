"""The compiled pneumatic cylinder is its Python source, bit for bit (eh_msgs_util.jit).

One fixed run (from a start near the far end: into the stop at x = L, held there, pulled
off, a fast reversal, slow reversals with stick-slip, a parameter change mid-run, the
homing stop at x = 0) is traced in this process, where the kernels are compiled, and in
a subprocess with EH_BENCH_JIT=0, where they are plain Python. Every tick's
``truth_values()`` and ``measure_values()`` (noise on) must be the same floats exactly.
"""

from __future__ import annotations

import json
import math
import sys

import pytest

from eh_msgs_util import jit
from kernels import uncompiled_trace
from eh_plant_sim.models.pneumatic_cylinder import PneumaticCylinderModel, PneumaticCylinderParams
from eh_plant_sim.presets import PRESETS

DT = 1e-3
TICKS = 2600
CHANGE_TICK = 700
CHANGE = {"supply_pressure_gauge_pa": 5.0e5, "static_friction_n": 50.0, "bristle_damping_n_s_m": 3.0e3,
          "valve_bandwidth_hz": 60.0, "velocity_filter_hz": 80.0, "payload_initial_kg": 14.0}


def command(k: int) -> float:
    t = k * DT
    if t < 0.35:
        return 8.0   # extend into the stop at x = L and stay pressed on it
    if t < 0.6:
        return 1.5   # pulled off the stop, fast retraction
    if t < 1.3:
        return 5.0 + 0.15 * math.sin(2.0 * math.pi * 2.0 * t)  # slow reversals: stick-slip
    return 0.0       # the homing command: full speed into the stop at x = 0, pinned there


def trace() -> dict:
    """Every tick's truth and readings as float.hex strings, and the sub-step counts."""
    mapping = {k: v for k, v in PRESETS.load("huang2008_rig").items() if k not in ("preset", "bench")}
    mapping.update(initial_position_m=0.93, initial_pressure_1_gauge_pa=3.0e5, initial_pressure_2_gauge_pa=3.5e5,
                   initial_valve_voltage_v=5.0)
    model = PneumaticCylinderModel(PneumaticCylinderParams.from_mapping(mapping))
    truth, readings, substeps, contact = [], [], [], []
    for k in range(TICKS):
        if k == CHANGE_TICK:
            model.update_parameters(CHANGE)
        readings.append([float(v).hex() for v in model.measure_values()])
        truth.append([float(v).hex() for v in model.truth_values()])
        model.step(command(k), DT)
        state = model.true_state()
        substeps.append(int(state["substeps_last_step"]))
        contact.append(state["end_stop_contact"])
    return {"compiled": jit.COMPILED, "truth": truth, "readings": readings, "substeps": substeps,
            "contact": contact, "truth_names": list(model.truth_names), "signal_names": list(model.signal_names)}


def first_difference(a: list, b: list, names: list) -> str:
    for k, (ra, rb) in enumerate(zip(a, b)):
        for name, va, vb in zip(names, ra, rb):
            if va != vb:
                return f"tick {k}, {name}: {float.fromhex(va)!r} compiled, {float.fromhex(vb)!r} Python"
    return "lengths differ"


@pytest.mark.skipif(not jit.COMPILED, reason="kernels not compiled in this process (numba missing or EH_BENCH_JIT=0)")
def test_compiled_run_equals_the_python_source_bit_for_bit():
    compiled = trace()
    python = uncompiled_trace(__file__)
    assert compiled["compiled"] and not python["compiled"]
    # the run covers what it claims: both stops, stick-slip sub-step counts and fast-move ones
    assert 1.0 in compiled["contact"] and -1.0 in compiled["contact"]
    assert max(compiled["substeps"]) >= 10 and min(compiled["substeps"]) <= 3
    assert compiled["substeps"] == python["substeps"]
    assert compiled["truth"] == python["truth"], first_difference(compiled["truth"], python["truth"],
                                                                  compiled["truth_names"])
    assert compiled["readings"] == python["readings"], first_difference(compiled["readings"], python["readings"],
                                                                        compiled["signal_names"])


if __name__ == "__main__":  # the uncompiled side, run by the test in a subprocess
    json.dump(trace(), sys.stdout)
