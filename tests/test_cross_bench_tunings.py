"""The tunings of ``pid`` and ``fat-amssc`` for the benches other than their home bench.

Presets pid_guan2008, pid_huang2008, fat_amssc_guan2008, fat_amssc_wang2022
(scripts/studies/tune.py, docs/tuning.md; docs/controllers/pid.md and
docs/controllers/huang2008_fat_amssc.md, "On the other benches"). Each runnable tuning is
simulated in process on its bench for a few seconds (its figures are reached inside the
first seconds of the evaluation window) and must beat a bound measured with margin and
be far better than the home gains moved to that bench with only the command changed.
"""

from __future__ import annotations

import numpy as np
import pytest

from eh_bench.bench.compatibility import pairing
from eh_bench.bench.inprocess import simulate
from eh_bench.bench.parameter_files import plant_model_parameters
from eh_bench.bench.scenarios import load_scenario
from eh_controllers.presets import PRESETS
from eh_controllers.registry import controller_spec, make_law, preset_mapping, tuning_preset
from eh_plant_sim.registry import PLANTS

#: preset -> (controller, bench, command limits, output offset / valve null)
TUNINGS = {
    "pid_guan2008": ("pid", "valve_cylinder", (-10.0, 10.0), 0.0),
    "pid_huang2008": ("pid", "pneumatic_cylinder", (0.0, 10.0), 5.0),
    "fat_amssc_guan2008": ("fat-amssc", "valve_cylinder", (-10.0, 10.0), 0.0),
    "fat_amssc_wang2022": ("fat-amssc", "pump_cylinder", (-10.0, 10.0), 0.0),
}

#: (preset, scenario, duration s, bound on max|e| over the window in m, measured max|e| in m)
RUNS = [
    ("pid_guan2008", "guan2008-sine", 4.0, 0.6e-3, 0.469e-3),
    ("pid_guan2008", "guan2008-sine-long-pipes", 4.0, 0.6e-3, 0.473e-3),
    ("pid_huang2008", "huang2008-step", 5.0, 0.4e-3, 0.318e-3),
    ("fat_amssc_guan2008", "guan2008-sine", 4.0, 3.0e-3, 2.504e-3),
    ("fat_amssc_guan2008", "guan2008-sine-long-pipes", 4.0, 3.0e-3, 2.497e-3),
]

#: a run's command at a limit for more than this share of the window: a limit cycle
MAX_SATURATED = 0.05

_OUTPUT_KEYS = ("command_name", "command_limits", "output_offset", "valve_null_voltage_v", "output_gain_v",
                "command_min_v", "command_max_v")


def _home_gains(controller: str) -> dict:
    """The home preset's parameters without its output settings (those stay the bench tuning's)."""
    return {k: v for k, v in preset_mapping(controller).items()
            if k not in _OUTPUT_KEYS and k not in ("preset", "law", "controller", "bench")
            and not k.startswith("reference.")}


def _figures(run, scenario) -> dict:
    e = run.tracking_error()
    w = run.in_window()
    lo, hi = PLANTS[scenario.bench].model.command_limits
    u = run.command
    return {
        "max_abs_error_m": float(np.max(np.abs(e[w]))),
        "saturated": float(np.mean((u[w] <= lo + 1e-9) | (u[w] >= hi - 1e-9))),
    }


def _assert_inside_the_stroke(run, scenario) -> None:
    x = run.column("x_m")
    stroke = float(plant_model_parameters(scenario, scenario.seed)["stroke_m"])
    margin = 1e-3 * stroke
    if scenario.bench == "pneumatic_cylinder":  # x = 0 is the retracted stop it starts at (homing)
        assert x.max() < stroke - margin
        assert x[run.t_s >= 1.0].min() > margin
    else:                                       # x = 0 is mid-stroke
        assert np.abs(x).max() < stroke / 2.0 - margin


@pytest.mark.parametrize("preset", sorted(TUNINGS))
def test_each_tuning_is_registered_and_builds_for_its_bench(preset):
    controller, bench, limits, offset = TUNINGS[preset]
    spec = controller_spec(controller)
    assert spec.tunings[bench] == preset != spec.preset
    assert tuning_preset(controller, bench=bench) == preset
    mapping = PRESETS.load(preset)
    assert mapping["preset"] == preset
    assert mapping["controller"] == controller and mapping["law"] == spec.law
    law = make_law(controller, bench=bench)
    assert tuple(law.command_limits) == limits == tuple(PLANTS[bench].model.command_limits)
    assert mapping.get("output_offset", mapping.get("valve_null_voltage_v")) == offset
    # the preset's own numbers, not the home tuning's
    assert law.config_mapping() != make_law(controller).config_mapping()


@pytest.mark.parametrize("preset, scenario_name, duration_s, bound_m, measured_m", RUNS,
                         ids=[f"{r[0]}-{r[1]}" for r in RUNS])
def test_the_tuning_tracks_its_bench_within_the_measured_bound(preset, scenario_name, duration_s, bound_m,
                                                               measured_m):
    controller = TUNINGS[preset][0]
    scenario = load_scenario(scenario_name)
    run = simulate(scenario, controller, duration_s=duration_s)
    assert np.all(np.isfinite(run.state)) and np.all(np.isfinite(run.command))
    _assert_inside_the_stroke(run, scenario)
    figures = _figures(run, scenario)
    assert figures["saturated"] <= MAX_SATURATED
    assert figures["max_abs_error_m"] < bound_m
    assert figures["max_abs_error_m"] == pytest.approx(measured_m, rel=0.1)


@pytest.mark.parametrize("preset, scenario_name, duration_s, factor, saturated", [
    ("pid_guan2008", "guan2008-sine", 4.0, 20.0, 0.9),        # home gains: 20.4 mm, valve at a limit 99 % of the time
    ("pid_huang2008", "huang2008-step", 5.0, 100.0, 0.9),     # 283 mm, 0/10 V limit cycle
    ("fat_amssc_guan2008", "guan2008-sine", 4.0, 3.0, 0.1),   # 11.4 mm, 11 % saturated
])
def test_the_home_gains_moved_to_the_bench_are_much_worse(preset, scenario_name, duration_s, factor, saturated):
    controller = TUNINGS[preset][0]
    scenario = load_scenario(scenario_name)
    tuned = _figures(simulate(scenario, controller, duration_s=duration_s), scenario)
    home = _figures(simulate(scenario, controller, duration_s=duration_s,
                             law_overrides=_home_gains(controller)), scenario)
    assert home["max_abs_error_m"] > factor * tuned["max_abs_error_m"]
    assert home["saturated"] > saturated and MAX_SATURATED >= tuned["saturated"]


def test_fat_amssc_drives_the_pump_and_holds_a_micrometre_band():
    # The law names its command after the bench (command_name: motor_command_V in the tuning).
    verdict = pairing("fat-amssc", "pump_cylinder")
    assert verdict.runs and verdict.tuning == "fat_amssc_wang2022"
    scenario = load_scenario("wang2022-s-curve")
    run = simulate(scenario, "fat-amssc", duration_s=8.0)   # the 0.1 mm step at 5 s, held 3 s
    assert np.all(np.isfinite(run.state)) and np.all(np.isfinite(run.command))
    _assert_inside_the_stroke(run, scenario)
    figures = _figures(run, scenario)
    assert figures["saturated"] == 0.0
    e = run.tracking_error()
    hold = run.t_s >= 7.4                                   # the last 20 % of the 5..8 s window
    band = float(np.max(np.abs(e[hold])))
    assert band < 2.0e-6                                    # measured 1.0 um, true position
    # the design-rule start point the search began from is far worse
    x0 = {"k1_per_s": 74.415, "k2_per_s": 32.251, "k3_per_s": 180.0, "q_f": 2.546e-08, "sigma_2": 5.124e-12}
    start = simulate(scenario, "fat-amssc", duration_s=8.0, law_overrides=x0)
    assert float(np.max(np.abs(start.tracking_error()[hold]))) > 3 * band
