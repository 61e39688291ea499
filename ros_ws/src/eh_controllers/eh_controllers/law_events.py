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

"""Changes of a control law's parameters during a run: scheduled, or set live over ROS.

The controller's ``events`` (a scenario's ``controller_events``) is a list of law
changes in the plant's event form, ``set`` only::

    controller_events:
      - {time_s: 4.0, set: {lambda_per_s: 8.0}}
      - {time_s: 6.0, set: {h_gain: 10.0, d1: 0.1}}

A :class:`LawSchedule` applies them to the law, each at the first tick with
``t >= time_s`` (1 ns tolerance), before that tick's state is answered; a change set
live (a ROS parameter of the controller node) is applied by the same code at the
next tick answered. The law validates every change (``ControlLaw.update_parameters``:
start-up's checks, and a start-up-only parameter is refused), and keeps its state.
Every change comes back as a record with the plant's keys (``eh_plant_sim.events``,
docs/faults.md) and ``"node": "controller"``. No rclpy import.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from eh_msgs_util import bounded_json, params as _params
from eh_msgs_util.timebase import TICK_PERIOD_S

from .laws.base import ControlLaw, LawParameters

__all__ = [
    "EVENT_FIELDS",
    "LawEvent",
    "LawEventError",
    "LawSchedule",
    "RECORD_KEYS",
    "TIME_TOLERANCE_S",
    "law_events_from_json",
    "law_events_to_json",
    "parse_law_events",
]

#: Fields of one scheduled law change.
EVENT_FIELDS = ("time_s", "set")
#: Keys of every record: the plant's (eh_plant_sim.events.RECORD_KEYS), then the node that made the change.
RECORD_KEYS = ("tick", "time_s", "scheduled_time_s", "event", "action", "kind", "target", "value",
               "previous", "duration_s", "reason", "node")
#: A change at time_s applies at the first tick with t >= time_s - TIME_TOLERANCE_S (as the plant's events).
TIME_TOLERANCE_S = 1e-9
#: ``reason`` of a record: a scheduled change, or one set while running (a ROS parameter).
REASON_EVENT, REASON_PARAMETER = "event", "parameter"


class LawEventError(ValueError):
    """A law change is malformed, or the law refuses it."""


@dataclass(frozen=True)
class LawEvent:
    """One scheduled change ``{parameter: value}`` of the law at ``time_s``; ``index`` in its list."""

    time_s: float
    changes: Mapping[str, Any]
    index: int | None = None

    def to_mapping(self) -> dict[str, Any]:
        """The event in the scenario-file form, which :func:`parse_law_events` reads back."""
        return {"time_s": self.time_s, "set": {k: _params.json_value(v) for k, v in self.changes.items()}}


def _where(index: int | None) -> str:
    return f"controller_events[{index}]" if index is not None else "controller event"


def _parse(item: Any, index: int | None, params_class: type | None, duration_s: float | None) -> LawEvent:
    where = _where(index)
    if isinstance(item, LawEvent):
        item = item.to_mapping()
    if not isinstance(item, Mapping):
        raise LawEventError(f"{where}: expected a mapping like {{time_s: 4.0, set: {{lambda_per_s: 8.0}}}}, "
                            f"got {item!r}")
    unknown = [k for k in item if k not in EVENT_FIELDS]
    if unknown:
        hints = []
        for key in unknown:
            close = difflib.get_close_matches(str(key), EVENT_FIELDS, n=1)
            hints.append(f"{key!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise LawEventError(f"{where}: unknown field(s) {', '.join(hints)}; a law change has only "
                            f"'time_s' and 'set' (faults are the plant's events)")
    if "time_s" not in item or "set" not in item:
        raise LawEventError(f"{where}: needs 'time_s' (seconds from the start of the run) and 'set' "
                            f"({{parameter: value}})")
    time_s = item["time_s"]
    if isinstance(time_s, bool) or not isinstance(time_s, (int, float)) or not math.isfinite(time_s) or time_s < 0:
        raise LawEventError(f"{where}: field 'time_s' must be a finite number >= 0, got {time_s!r}")
    time_s = float(time_s)
    if duration_s is not None and time_s > duration_s + TIME_TOLERANCE_S:
        raise LawEventError(f"{where}: field 'time_s' = {time_s:g} is after the run's end (duration_s {duration_s:g})")
    changes = item["set"]
    if not isinstance(changes, Mapping) or not changes:
        raise LawEventError(f"{where}: field 'set' must be a non-empty mapping {{parameter: value}}, got {changes!r}")
    checked = {}
    for name, value in changes.items():
        if not isinstance(name, str):
            raise LawEventError(f"{where}: field 'set': parameter names are strings, got {name!r}")
        if params_class is not None:
            try:
                value = _params.check_field(params_class, name, value)
            except ValueError as exc:
                raise LawEventError(f"{where}: field 'set': {exc}") from None
        elif not isinstance(value, (bool, int, float, str, list, tuple)):
            raise LawEventError(f"{where}: field 'set': parameter {name!r} needs a value, got {value!r}")
        elif isinstance(value, tuple):
            value = list(value)  # as JSON and YAML give it
        checked[name] = value
    return LawEvent(time_s, checked, index)


def parse_law_events(items: Any, params_class: type | None = None,
                     duration_s: float | None = None) -> tuple[LawEvent, ...]:
    """A list of law changes -> LawEvents sorted by time (equal times keep their order).

    ``params_class``: the law's parameter class (names, types and ranges checked);
    None checks the form only (a scenario, which any of several laws may run).
    ``duration_s``: the run's length, later changes are refused. None or [] -> ().
    """
    if items is None:
        return ()
    if isinstance(items, (str, bytes, Mapping)) or not isinstance(items, Iterable):
        raise LawEventError(f"controller_events: expected a list of law changes, got {type(items).__name__}")
    events = [_parse(item, i, params_class, duration_s) for i, item in enumerate(items)]
    return tuple(sorted(events, key=lambda e: e.time_s))


def law_events_to_json(events: Iterable[LawEvent | Mapping[str, Any]]) -> str:
    """The changes as one JSON string: the controller node's ``events`` parameter.

    Parsed events are written in the order of their list (``index``), so that the node
    numbers them as the scenario does.
    """
    events = list(events)
    indexed = [(e.index, e) for e in events if isinstance(e, LawEvent) and e.index is not None]
    if len(indexed) == len(events):
        events = [e for _, e in sorted(indexed, key=lambda pair: pair[0])]
    return json.dumps([e.to_mapping() if isinstance(e, LawEvent) else dict(e) for e in events], allow_nan=False)


def law_events_from_json(text: str, params_class: type | None = None) -> tuple[LawEvent, ...]:
    """Inverse of :func:`law_events_to_json`; "" is no change."""
    if not isinstance(text, str):
        raise LawEventError(f"events: expected a JSON string, got {type(text).__name__}")
    try:
        items = bounded_json.loads(text) if text.strip() else []
    except ValueError as exc:
        raise LawEventError(f"events: {exc}") from None
    return parse_law_events(items, params_class)


class LawSchedule:
    """A law's scheduled changes and the ones set live, applied tick by tick and recorded.

    Built before the run: every scheduled change is checked against the law's
    parameters in time order (as the plant's schedule is), so an inconsistent
    sequence fails at start-up naming the change. :meth:`add_live` checks a change
    against the law as it will be at the next tick and queues it; :meth:`due` applies
    what is due. ``next_s``: when something is due next (``-inf`` while a live change
    waits, ``inf`` when nothing does), for a loop that skips :meth:`due` until then.
    """

    def __init__(self, law: ControlLaw, events: Iterable[Any] = ()) -> None:
        self.law = law
        self._params_class = type(law.params)
        parsed = parse_law_events(list(events or ()), self._params_class)
        params = law.params
        for event in parsed:
            try:
                params = _params.replace_while_running(params, event.changes)
                _params.check_derivable(law, params, event.changes)
            except ValueError as exc:
                raise LawEventError(f"{_where(event.index)} (time_s {event.time_s:g}): {exc}") from None
        self._events = parsed
        self._times = [event.time_s for event in parsed]
        self._next = 0
        self._live: list[dict[str, Any]] = []
        self._live_params: LawParameters | None = None  # the law's parameters once the queued live changes apply
        #: every record :meth:`due` returned, in order
        self.history: list[dict[str, Any]] = []
        self.next_s = self._next_time()

    @property
    def events(self) -> tuple[LawEvent, ...]:
        """The scheduled changes, sorted by time."""
        return self._events

    def pending(self) -> tuple[LawEvent, ...]:
        """Scheduled changes not applied yet."""
        return self._events[self._next:]

    def _next_time(self) -> float:
        if self._live:
            return -math.inf
        return self._times[self._next] if self._next < len(self._times) else math.inf

    def check(self, changes: Mapping[str, Any]) -> dict[str, Any]:
        """``changes`` checked as the law would check them at the next tick; ValueError says why not."""
        if not isinstance(changes, Mapping) or not changes:
            raise LawEventError(f"a law change is a non-empty mapping {{parameter: value}}, got {changes!r}")
        base = self._live_params if self._live_params is not None else self.law.params
        _params.check_derivable(self.law, _params.replace_while_running(base, changes), changes)
        return dict(changes)

    def add_live(self, changes: Mapping[str, Any]) -> None:
        """Queue a change set while running (checked now): applied by the next :meth:`due`, whatever its time."""
        changes = self.check(changes)
        base = self._live_params if self._live_params is not None else self.law.params
        self._live_params = _params.replace_while_running(base, changes)
        self._live.append(changes)
        self.next_s = -math.inf

    def due(self, tick: int, t_s: float | None = None) -> list[dict[str, Any]]:
        """Apply what is due at ``tick`` (before its state is answered); the records of what changed.

        First the scheduled changes with ``time_s <= t_s`` (in time order, equal times in
        list order), then the live ones in the order they were set. A change the law
        refuses now (a live change since made it invalid) is recorded as ``skipped``
        with the reason, and the run goes on.
        """
        if t_s is None:
            t_s = tick * TICK_PERIOD_S
        limit = t_s + TIME_TOLERANCE_S
        records: list[dict[str, Any]] = []
        while self._next < len(self._times) and self._times[self._next] <= limit:
            event = self._events[self._next]
            self._next += 1
            records.extend(self._apply(event.changes, tick, t_s, event.time_s, event.index, REASON_EVENT))
        live, self._live, self._live_params = self._live, [], None
        for changes in live:
            records.extend(self._apply(changes, tick, t_s, None, None, REASON_PARAMETER))
        self.next_s = self._next_time()
        self.history.extend(records)
        return records

    def _apply(self, changes: Mapping[str, Any], tick: int, t_s: float, scheduled_s: float | None,
               index: int | None, reason: str) -> list[dict[str, Any]]:
        try:
            previous = self.law.update_parameters(changes)
        except ValueError as exc:
            where = f"{_where(index)} (time_s {scheduled_s:g})" if scheduled_s is not None else "live change"
            return [_record(tick, t_s, scheduled_s, index, "skipped", None, None, None,
                            f"{where} refused at tick {tick}: {exc}")]
        now = self.law.params.to_mapping()
        return [_record(tick, t_s, scheduled_s, index, "set", name, now[name], previous[name], reason)
                for name in changes]


def _record(tick: int, t_s: float, scheduled_s: float | None, index: int | None, action: str,
            target: str | None, value: Any, previous: Any, reason: str) -> dict[str, Any]:
    return {
        "tick": int(tick),
        "time_s": float(t_s),
        "scheduled_time_s": None if scheduled_s is None else float(scheduled_s),
        "event": index,
        "action": action,
        "kind": None,
        "target": target,
        "value": _params.json_value(value),
        "previous": _params.json_value(previous),
        "duration_s": None,
        "reason": reason,
        "node": "controller",
    }
