"""The ROS 2 parameter files a run hands to its nodes.

The same mappings feed the in-process simulation, so a bench over ROS and an
in-process run of one scenario are configured identically.
"""

from __future__ import annotations

from pathlib import Path
from collections.abc import Mapping
from typing import Any

import yaml

from eh_controllers.law_events import law_events_to_json
from eh_controllers.registry import controller_spec
from eh_msgs_util.params import check_field
from eh_plant_sim.events import bench_vocabulary, events_to_json
from eh_plant_sim.presets import PRESETS as PLANT_PRESETS

from .scenarios import Scenario


def plant_model_parameters(scenario: Scenario, seed: int) -> dict[str, Any]:
    """The plant model's flat parameters: preset, then scenario overrides, then the seed."""
    preset = PLANT_PRESETS.load(scenario.plant_preset)
    if preset.get("bench", scenario.bench) != scenario.bench:
        raise ValueError(
            f"scenario {scenario.name}: plant preset {scenario.plant_preset!r} is for bench "
            f"{preset['bench']!r}, the scenario for {scenario.bench!r}"
        )
    mapping = {k: v for k, v in preset.items() if k not in ("preset", "bench")}
    mapping.update(scenario.plant_overrides)
    mapping["seed"] = int(seed)
    return _typed(scenario.bench, mapping)


def _typed(bench: str, mapping: Mapping[str, Any]) -> dict[str, Any]:
    """Each value as its parameter's type: a scenario's ``5000000`` for a double is ``5000000.0``.

    The node declares every parameter with its type and, as ROS 2 does, refuses an
    integer for a double; YAML writes a whole float read from a scenario as one. A value
    that does not pass is left as it is, for the node to name (and ``eh-bench run`` to
    report as a failed start).
    """
    params_class = bench_vocabulary(bench)["params_class"]
    out = {}
    for name, value in mapping.items():
        try:
            value = check_field(params_class, name, value)
        except ValueError:
            pass
        out[name] = list(value) if isinstance(value, tuple) else value
    return out


def reference_parameters(scenario: Scenario) -> dict[str, Any]:
    return dict(scenario.reference)


def run_description(scenario: Scenario, controller: str, duration_s: float, seed: int, mode: str) -> dict:
    start, end = scenario.window_for(duration_s)
    return {
        "scenario": scenario.name,
        "description": scenario.description,
        "controller": controller,
        "duration_s": float(duration_s),
        "evaluation_window_s": [start, end],
        "targets": {k: float(v) for k, v in scenario.targets.items()},
        "paper": {c: {k: float(v) for k, v in m.items()} for c, m in scenario.paper.items()},
        "seed": int(seed),
        "clock_mode": mode,
    }


def plant_node_parameters(scenario: Scenario, controller: str, duration_s: float, seed: int,
                          mode: str, state_subscribers: int, recorder: bool) -> dict[str, Any]:
    """``recorder``: a recorder is among the state subscribers and lockstep waits for it."""
    return {
        "bench": scenario.bench,
        "preset": scenario.plant_preset,
        "clock_mode": mode,
        "duration_s": float(duration_s),
        "wait_for_state_subscribers": int(state_subscribers),
        "wait_for_recorder": bool(recorder) and mode == "lockstep",
        **plant_model_parameters(scenario, seed),
        "events": events_to_json(scenario.events),
        "run": run_description(scenario, controller, duration_s, seed, mode),
    }


def controller_node_parameters(scenario: Scenario, controller: str, command_subscribers: int,
                               wait_for_recorder: bool) -> dict[str, Any]:
    spec = controller_spec(controller)
    return {
        "controller": spec.name,
        "bench": scenario.bench,   # selects the controller's tuning for this bench
        "use_sim_time": True,
        "wait_for_command_subscribers": int(command_subscribers),
        "wait_for_recorder": bool(wait_for_recorder),
        "events": law_events_to_json(scenario.controller_events),
        "reference": reference_parameters(scenario),
    }


def _ros_safe(value: Any) -> Any:
    """ROS parameters have no maps of lists of mixed types or nulls; JSON-encode what does not fit.

    Empty maps are left out: rcl's YAML parser files the keys that follow ``key: {}``
    under ``key`` (``run.targets: {}`` turned ``run.paper`` into ``run.targets.paper``).
    """
    if isinstance(value, Mapping):
        return {k: _ros_safe(v) for k, v in value.items()
                if v is not None and not (isinstance(v, Mapping) and not v)}
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return [float(v) for v in value]
        return [str(v) for v in value]
    return value


def write_parameter_file(path: Path, node_name: str, parameters: Mapping[str, Any]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    text = yaml.safe_dump({node_name: {"ros__parameters": _ros_safe(parameters)}}, sort_keys=False)
    path.write_text(text)
    return path
