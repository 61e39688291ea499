"""Extreme values of every parameter, changed while running: refused with a reason, or taken, never a crash.

Every float parameter of every plant and every registered law gets, as a run-time change,
values at and beyond the ends of what a float can hold. A change is either refused with a
ValueError (what the nodes turn into a refusal with its reason) or taken; and after one
that is taken, the next ticks raise nothing but ValueError either (the nodes refuse a
non-finite command and go on). A value inside its range can still make a derived constant
impossible (a spool frequency of 1e-300 Hz squares to 0): that is refused too, when the
change is asked for, not when the run reaches it.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import pytest

from eh_controllers.law_events import LawSchedule
from eh_controllers.registry import CONTROLLERS, make_law
from eh_controllers.trajectories import trajectory_from_mapping
from eh_msgs_util import params as _params
from eh_msgs_util.timebase import TICK_PERIOD_S
from eh_plant_sim.events import EventScheduler
from eh_plant_sim.faults import FaultLayer
from eh_plant_sim.registry import PLANTS, make_plant

EXTREMES = (0.0, 5e-324, 1e-300, 1e-12, 1e12, 1e300, -1e-300, -1e300, math.inf, -math.inf, math.nan)


def _each_change_taken(owner):
    """Copies of ``owner``, one per float parameter and extreme value, with the change made where it was taken.

    A change may only be taken or refused with a ValueError (anything else fails the test here).
    """
    for field in dataclasses.fields(owner.params):
        if not isinstance(getattr(owner.params, field.name), float):
            continue
        for value in EXTREMES:
            trial = copy.deepcopy(owner)
            try:
                trial.update_parameters({field.name: value})
            except ValueError:
                continue
            yield trial


def _ticks_raise_only_value_errors(tick) -> None:
    try:
        for k in range(3):
            tick(k)
    except ValueError:
        pass  # the nodes refuse a non-finite command or reading and go on


@pytest.mark.parametrize("bench", sorted(PLANTS))
def test_a_plant_takes_or_refuses_every_extreme_value_and_keeps_stepping(bench):
    for plant in _each_change_taken(make_plant(bench, {})):
        def tick(_k, plant=plant):
            plant.measure_values()
            plant.step(plant.safe_command, TICK_PERIOD_S)
        _ticks_raise_only_value_errors(tick)


@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
def test_a_law_takes_or_refuses_every_extreme_value_and_keeps_answering(controller):
    law = make_law(controller)
    reference = trajectory_from_mapping({"type": "constant", "value_m": 0.01}).evaluate(0.0)
    signals = {name: 6.0e6 if name.startswith("p") else 1e-3 for name in law.required_signals}
    for trial in _each_change_taken(law):
        _ticks_raise_only_value_errors(
            lambda k, trial=trial: trial.update(k * TICK_PERIOD_S, signals, reference, TICK_PERIOD_S))


def test_a_change_whose_derived_constants_cannot_be_computed_is_refused_when_asked_for():
    """asmc inverts a spool lag of natural frequency valve_inverse_hz: 1e-300 Hz is in range, its square is 0."""
    law = make_law("asmc")
    before = law.params
    with pytest.raises(ValueError, match=r"valve_inverse_hz = 1e-300: the constants derived from the parameters "
                                         r"cannot be computed \(float division by zero\)"):
        law.update_parameters({"valve_inverse_hz": 1e-300})
    assert law.params is before  # nothing changed
    schedule = LawSchedule(law, ())
    with pytest.raises(ValueError, match="cannot be computed"):
        schedule.add_live({"valve_inverse_hz": 1e-300})  # what the node's parameter callback calls
    assert schedule.due(0) == []
    with pytest.raises(ValueError, match=r"controller_events\[0\] \(time_s 1\): valve_inverse_hz = 1e-300: .*cannot be computed"):
        LawSchedule(law, [{"time_s": 1.0, "set": {"valve_inverse_hz": 1e-300}}])  # scheduled: refused at start-up


@dataclasses.dataclass(frozen=True)
class _Gain:
    frequency_hz: float = 1.0

    def to_mapping(self) -> dict:
        return dataclasses.asdict(self)


class _Lag:
    """A stand-in owner that derives 1 / (2 pi f)^2, as the laws' and models' ``_derive`` do."""

    def __init__(self) -> None:
        self.params = _Gain()
        self._derive()

    def _derive(self) -> None:
        self.tau = 1.0 / (2.0 * math.pi * self.params.frequency_hz) ** 2


def test_install_rolls_back_an_underivable_change_and_says_why_and_the_check_touches_nothing():
    owner = _Lag()
    with pytest.raises(ValueError, match=r"frequency_hz = 1e-300: .* cannot be computed \(float division by zero\)"):
        _params.check_derivable(owner, _Gain(1e-300), {"frequency_hz": 1e-300})
    with pytest.raises(ValueError, match="cannot be computed"):
        _params.install(owner, _Gain(1e-300), {"frequency_hz": 1e-300})
    assert owner.params == _Gain() and owner.tau == 1.0 / (2.0 * math.pi) ** 2
    _params.check_derivable(owner, _Gain(2.0), {"frequency_hz": 2.0})
    assert owner.params == _Gain()  # checked on a copy
    assert _params.install(owner, _Gain(2.0), {"frequency_hz": 2.0}) == {"frequency_hz": 1.0}


def test_a_plant_change_asked_for_while_running_is_checked_and_applied():
    layer = FaultLayer(make_plant("valve_cylinder", {}))
    scheduler = EventScheduler([], layer)
    scheduler.add({"time_s": 0.0, "set": {"mass_kg": 90.0}})
    assert [r["action"] for r in scheduler.due(0, 0.0)] == ["set"]
    assert layer.params.mass_kg == 90.0
