"""A scenario simulated in one process, tick for tick as the bench runs it over ROS.

Same parameter mappings, same order within a tick (the scenario's events due
at t_k apply, measure at t_k, the law answers, the plant holds that command over
the next tick), so its figures are the bench's figures without the middleware:
what tests and sweeps use. The plant runs inside a FaultLayer, transparent until
an event sets a fault (docs/faults.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from eh_controllers.registry import make_law
from eh_controllers.trajectories import trajectory_from_mapping
from eh_msgs_util.timebase import TICK_PERIOD_S
from eh_plant_sim.command_guard import CommandGuard
from eh_plant_sim.events import TIME_TOLERANCE_S, EventScheduler
from eh_plant_sim.faults import FaultLayer
from eh_plant_sim.registry import make_plant

from .parameter_files import plant_model_parameters, reference_parameters
from .scenarios import Scenario


@dataclass
class InProcessRun:
    scenario: str
    controller: str
    t_s: np.ndarray
    signal_names: tuple[str, ...]
    state: np.ndarray            # (n, len(signal_names)), measured
    command: np.ndarray          # (n,), as the law gave it
    reference: np.ndarray        # (n, 4): xd, xd_dot, xd_ddot, xd_dddot
    estimate_names: tuple[str, ...]
    estimates: np.ndarray        # (n, len(estimate_names))
    estimate_bounds: dict
    window_s: tuple[float, float]
    events: list = field(default_factory=list)   # records of the applied events (EventScheduler.due)

    def column(self, name: str) -> np.ndarray:
        return self.state[:, self.signal_names.index(name)]

    def tracking_error(self) -> np.ndarray:
        return self.column("x_m") - self.reference[:, 0]

    def in_window(self) -> np.ndarray:
        start, end = self.window_s
        return (self.t_s >= start - 1e-12) & (self.t_s <= end + 1e-12)

    def max_abs_error_m(self) -> float:
        return float(np.max(np.abs(self.tracking_error()[self.in_window()])))


def simulate(scenario: Scenario, controller: str, duration_s: float | None = None,
             seed: int | None = None, plant_overrides: dict | None = None,
             law_overrides: dict | None = None) -> InProcessRun:
    scenario.check_controller(controller)
    duration = scenario.duration_s if duration_s is None else float(duration_s)
    parameters = plant_model_parameters(scenario, scenario.seed if seed is None else seed)
    parameters.update(plant_overrides or {})
    plant = FaultLayer(make_plant(scenario.bench, parameters))
    scheduler = EventScheduler(scenario.events, plant)
    law = make_law(controller, law_overrides or {}, bench=scenario.bench)
    trajectory = trajectory_from_mapping(reference_parameters(scenario))
    guard = CommandGuard(plant.command_limits, plant.safe_command)
    required = tuple(law.required_signals)
    names = tuple(plant.signal_names)
    pairs = [(name, names.index(name)) for name in required]
    estimate_names = tuple(law.estimates())

    n = round(duration / TICK_PERIOD_S)
    # Each row goes into its array at once: keeping a run's rows as Python objects
    # until the end is slower (a kilobyte a tick of live floats and tuples).
    state = np.empty((n, len(names)))
    command = np.empty(n)
    reference = np.empty((n, 4))
    estimates = np.empty((n, len(estimate_names)))
    dt = TICK_PERIOD_S
    measure, step, apply = plant.measure_values, plant.step, guard.apply
    evaluate, update = trajectory.evaluate, law.update
    estimate_values = law.estimate_values if estimate_names else None
    # the law reads the first signals of the state, in its order: zip stops after the last one
    prefix = required == names[:len(required)]
    next_event_s = scheduler.next_time_s()
    for k in range(n):
        t = k * dt
        if t + TIME_TOLERANCE_S >= next_event_s:  # else scheduler.due(k, t) would do nothing
            if any(record["action"] == "set" for record in scheduler.due(k, t)):
                guard.follow(plant.command_limits, plant.safe_command)
            next_event_s = scheduler.next_time_s()
        values = measure()  # plain floats: the law's arithmetic is scalar
        state[k] = values
        ref = evaluate(t)
        signals = dict(zip(required, values)) if prefix else {name: values[i] for name, i in pairs}
        u = update(t, signals, ref, dt)
        command[k] = u
        reference[k] = (ref.xd, ref.xd_dot, ref.xd_ddot, ref.xd_dddot)
        if estimate_values is not None:
            estimates[k] = estimate_values()
        step(apply(u), dt)
    return InProcessRun(
        scenario=scenario.name,
        controller=controller,
        t_s=np.arange(n) * TICK_PERIOD_S,
        signal_names=names,
        state=state,
        command=command,
        reference=reference,
        estimate_names=estimate_names,
        estimates=estimates,
        estimate_bounds=dict(law.estimate_bounds()),
        window_s=scenario.window_for(duration),
        events=list(scheduler.history),
    )
