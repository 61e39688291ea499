# Copyright 2026 eh-bench maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""One tick of the controller: the logic the controller node and the in-process simulation share.

For the state of tick k (the readings of the bench's signals, in the bench's
order): the law gets only the signals it declares (``required_signals``), the
reference at t_k, and answers with the command that the plant holds over
[t_k, t_k+1]. The reference and the law's adaptive estimates of the same tick
come back with it, for ``bench/reference`` and ``bench/estimates``.

Before that, :meth:`ControllerTick.apply_due_events` applies the law changes due at
t_k (``law_events.LawSchedule``: the scheduled ``events`` and the ones set live over
ROS), so the change acts from the answer to tick k on, in the node as in the
in-process simulation. No rclpy import.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Sequence
from typing import Any

from eh_msgs_util.timebase import TICK_PERIOD_S

from .law_events import TIME_TOLERANCE_S, LawSchedule
from .laws.base import ControlLaw
from .trajectories import Trajectory

__all__ = ["ControllerTick"]


class ControllerTick:
    """A law, its reference and its schedule of changes, answering the states of one bench.

    ``events``: the law's scheduled changes (mappings ``{time_s, set}``), or a
    :class:`~eh_controllers.law_events.LawSchedule` of this law (the node's, which
    also takes the changes set live).
    """

    def __init__(self, law: ControlLaw, trajectory: Trajectory, signal_names: Sequence[str],
                 events: LawSchedule | Iterable[Any] = ()) -> None:
        names = tuple(signal_names)
        required = tuple(law.required_signals)
        missing = [name for name in required if name not in names]
        if missing:
            raise ValueError(f"the law {law.name} needs {missing}, the bench sends {list(names)}")
        self.law = law
        self.trajectory = trajectory
        self.signal_names = names
        self.estimate_names = tuple(law.estimates())
        self._required = required
        self._indices = tuple(names.index(name) for name in required)
        # The law reads the first signals of the state, in its order: zip stops after them.
        self._prefix = required == names[: len(required)]
        schedule = events if isinstance(events, LawSchedule) else LawSchedule(law, events)
        if schedule.law is not law:
            raise ValueError("the law schedule belongs to another law")
        self.schedule = schedule

    def apply_due_events(self, tick: int) -> list[dict[str, Any]]:
        """Apply the law changes due at ``tick``, before its state is answered; the records (often none)."""
        t_s = tick * TICK_PERIOD_S
        if t_s + TIME_TOLERANCE_S < self.schedule.next_s:
            return []
        return self.schedule.due(tick, t_s)

    def answer(
        self, tick: int, values: Sequence[float]
    ) -> tuple[float, tuple[float, float, float, float], tuple[float, ...]]:
        """(command, reference (xd, xd_dot, xd_ddot, xd_dddot), estimates) for the state of ``tick``.

        The law may raise ValueError or ArithmeticError for a state it cannot use (a
        NaN from a sensor dropout): the caller decides what no answer means.
        """
        t_s = tick * TICK_PERIOD_S
        if self._prefix:
            signals = dict(zip(self._required, values))
        else:
            signals = {name: values[i] for name, i in zip(self._required, self._indices)}
        ref = self.trajectory.evaluate(t_s)
        command = self.law.update(t_s, signals, ref, TICK_PERIOD_S)
        estimates = self.law.estimate_values() if self.estimate_names else ()
        return command, (ref.xd, ref.xd_dot, ref.xd_ddot, ref.xd_dddot), estimates


def warm_up(law: ControlLaw, trajectory: Trajectory) -> None:
    """Run one tick of a copy of ``law``, so that a compiled tick is loaded now.

    A kernel is compiled (or loaded from its cache) on its first call, which can take
    seconds on a first run; the run's first tick must not pay for it, least of all in
    real time (the plant does the same, ``PlantTick.warm_up``). The readings are made
    up and the copy is dropped: the law itself is untouched.
    """
    scratch = copy.deepcopy(law)
    try:
        scratch.update(0.0, dict.fromkeys(law.required_signals, 0.0), trajectory.evaluate(0.0), TICK_PERIOD_S)
    except (ValueError, ArithmeticError):
        pass  # a law may refuse the made-up readings; the kernel was called all the same
