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

"""Time-stamped changes during a run: parameter steps, faults, clears (no rclpy).

A scenario's ``events:`` list (docs/faults.md is the manual)::

    events:
      - {time_s: 4.0, set: {external_force_n: 500.0}}             # load step
      - {time_s: 7.0, set: {supply_pressure_pa: 5.0e6}}           # supply pressure drop
      - {time_s: 8.0, fault: sensor_stuck, signal: p1_pa}
      - {time_s: 9.0, fault: sensor_dropout, signal: x_m, duration_s: 0.05}
      - {time_s: 10.0, fault: command_offset, value: 0.2}
      - {time_s: 12.0, clear: all}

is parsed by :func:`parse_events` into :class:`Event` objects, validated field by
field (errors name the event's index and the field), and applied by an
:class:`EventScheduler` to a :class:`~eh_plant_sim.faults.FaultLayer`: each event
at the first tick with ``t >= time_s`` (1 ns tolerance), before that tick's state
is measured. Every change it makes comes back from :meth:`EventScheduler.due` as a
JSON-able record (:data:`RECORD_KEYS`), which the node publishes and the
in-process run keeps; an event the plant refuses when it is due (a run-time change
made it invalid) comes back as a record with action ``skipped`` and the reason. A fault with
``duration_s`` clears itself
``duration_s`` after the tick it began (at least one tick later), recorded too.
"""

from __future__ import annotations

import bisect
import difflib
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import import_module
from typing import Any

from eh_msgs_util import bounded_json, params as _params

from .faults import FAULT_KINDS, FaultLayer, check_fault_value, supports_parameter_changes

__all__ = [
    "Event",
    "EventError",
    "EventScheduler",
    "EVENT_FIELDS",
    "RECORD_KEYS",
    "TIME_TOLERANCE_S",
    "parse_event",
    "parse_events",
    "bench_vocabulary",
    "parse_scenario_events",
    "events_to_json",
    "events_from_json",
    "parse_injection",
    "INJECTION_MAX_CHARS",
]

#: Fields an event mapping may have.
EVENT_FIELDS = ("time_s", "set", "fault", "clear", "signal", "value", "duration_s")
ACTIONS = ("set", "fault", "clear")
#: Keys of every record :meth:`EventScheduler.due` returns.
RECORD_KEYS = ("tick", "time_s", "scheduled_time_s", "event", "action", "kind", "target", "value",
               "previous", "duration_s", "reason")
#: An event at time_s applies at the first tick with t >= time_s - TIME_TOLERANCE_S.
TIME_TOLERANCE_S = 1e-9


class EventError(ValueError):
    """An event is invalid, or cannot be applied to this plant."""


@dataclass(frozen=True)
class Event:
    """One scheduled change.

    action ``set``: ``value`` is ``{parameter: new value}``, ``kind``/``target`` None.
    action ``fault``: ``kind`` a fault kind, ``target`` the signal (sensor faults) or
    None (actuator faults), ``value`` the fault's value or None, ``duration_s``
    None (until cleared) or > 0.
    action ``clear``: ``kind`` ``"all"`` or a fault kind, ``target`` a signal or None
    (every signal).
    ``index``: position in the list it was parsed from (None if built otherwise).
    """

    time_s: float
    action: str
    kind: str | None = None
    target: str | None = None
    value: Any = None
    duration_s: float | None = None
    index: int | None = None

    def to_mapping(self) -> dict[str, Any]:
        """The event in the scenario-file form; parse_event of it gives the event back."""
        out: dict[str, Any] = {"time_s": self.time_s}
        if self.action == "set":
            out["set"] = dict(self.value)
        else:
            out[self.action] = self.kind
            if self.target is not None:
                out["signal"] = self.target
            if self.value is not None:
                out["value"] = list(self.value) if isinstance(self.value, (list, tuple)) else self.value
            if self.duration_s is not None:
                out["duration_s"] = self.duration_s
        return out


# --------------------------------------------------------------------------- parsing
def _hint(word: Any, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _yaml_hint(value: Any) -> str:
    """A hint for numbers that YAML 1.1 (PyYAML, ROS 2) reads as strings, like 5.0e6."""
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return ""
        if not math.isfinite(number):
            return ""
        return f" (YAML reads {value!r} as a string: write {number:.6e}, with a '.' and a signed exponent)"
    return ""


def _number(where: str, field: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise EventError(f"{where}: field {field!r} must be a finite number, got {value!r}{_yaml_hint(value)}")
    return float(value)


def parse_event(item: Any, index: int | None = None, *, params_class: type | None = None,
                signal_names: Iterable[str] | None = None, startup_only: Iterable[str] = (),
                supports_set: bool = True, duration_s: float | None = None) -> Event:
    """One event from its mapping; EventError naming ``events[index]`` and the field otherwise.

    Optional vocabulary of the plant: ``params_class`` (parameter names, types and
    ranges of ``set``), ``signal_names`` (targets of sensor faults),
    ``startup_only`` (parameters that cannot change while running),
    ``supports_set`` (False: the model has no run-time parameter changes),
    ``duration_s`` (the run's length: later events are refused).
    """
    where = f"events[{index}]" if index is not None else "event"
    if not isinstance(item, Mapping):
        raise EventError(f"{where}: expected a mapping like {{time_s: 4.0, set: {{...}}}}, got {item!r}")
    unknown = [k for k in item if k not in EVENT_FIELDS]
    if unknown:
        raise EventError(
            f"{where}: unknown field(s) {', '.join(repr(k) + _hint(k, EVENT_FIELDS) for k in unknown)}; "
            f"allowed: {', '.join(EVENT_FIELDS)}"
        )
    if "time_s" not in item:
        raise EventError(f"{where}: field 'time_s' is missing (seconds from the start of the run)")
    time_s = _number(where, "time_s", item["time_s"])
    if time_s < 0.0:
        raise EventError(f"{where}: field 'time_s' must be >= 0, got {time_s!r}")
    if duration_s is not None and time_s > duration_s + TIME_TOLERANCE_S:
        raise EventError(f"{where}: field 'time_s' = {time_s:g} is after the run's end (duration_s {duration_s:g})")
    actions = [a for a in ACTIONS if a in item]
    if len(actions) != 1:
        raise EventError(
            f"{where}: needs exactly one of the fields 'set', 'fault', 'clear', got "
            f"{', '.join(repr(a) for a in actions) or 'none'}"
        )
    action = actions[0]

    def refuse(*fields: str) -> None:
        extra = [f for f in fields if f in item]
        if extra:
            raise EventError(f"{where}: field {extra[0]!r} does not go with {action!r}")

    signals = None if signal_names is None else tuple(signal_names)

    def check_signal(kind: str, required: bool) -> str | None:
        spec = FAULT_KINDS[kind]
        if not spec.sensor:
            if "signal" in item:
                raise EventError(f"{where}: field 'signal': {kind!r} acts on the command, not on a signal")
            return None
        if "signal" not in item:
            if required:
                raise EventError(f"{where}: field 'signal' is missing: {kind!r} acts on one measured signal")
            return None
        signal = item["signal"]
        if not isinstance(signal, str) or (signals is not None and signal not in signals):
            known = f"; this bench's signals: {', '.join(signals)}" if signals is not None else ""
            raise EventError(
                f"{where}: field 'signal': {signal!r} is not a signal{_hint(signal, signals or ())}{known}"
            )
        return signal

    def check_kind(field: str, kind: Any, allow_all: bool) -> str:
        if allow_all and kind == "all":
            return kind
        if not isinstance(kind, str) or kind not in FAULT_KINDS:
            choices = (["all"] if allow_all else []) + list(FAULT_KINDS)
            raise EventError(
                f"{where}: field {field!r}: unknown fault kind {kind!r}{_hint(kind, choices)}; "
                f"known: {', '.join(choices)}"
            )
        return kind

    if action == "set":
        refuse("signal", "value", "duration_s")
        changes = item["set"]
        if not isinstance(changes, Mapping) or not changes:
            raise EventError(f"{where}: field 'set' must be a non-empty mapping {{parameter: value}}, got {changes!r}")
        if not supports_set:
            raise EventError(
                f"{where}: field 'set': this bench's model does not support run-time parameter changes yet "
                f"(docs/faults.md)"
            )
        checked = {}
        for name, value in changes.items():
            if not isinstance(name, str):
                raise EventError(f"{where}: field 'set': parameter names are strings, got {name!r}")
            if name in startup_only:
                raise EventError(
                    f"{where}: field 'set': parameter {name!r} acts only at reset (initial state, noise seed) "
                    f"and cannot change while running"
                )
            if params_class is not None:
                try:
                    value = _params.check_field(params_class, name, value)
                except ValueError as exc:
                    raise EventError(f"{where}: field 'set': {exc}{_yaml_hint(value)}") from None
            elif not isinstance(value, (bool, int, float, str)):
                raise EventError(f"{where}: field 'set': parameter {name!r} needs a scalar value, got {value!r}")
            checked[name] = value
        return Event(time_s, "set", value=checked, index=index)

    if action == "fault":
        kind = check_kind("fault", item["fault"], allow_all=False)
        target = check_signal(kind, required=True)
        try:
            value = check_fault_value(kind, item.get("value"))
        except ValueError as exc:
            raise EventError(f"{where}: field 'value': {exc}{_yaml_hint(item.get('value'))}") from None
        dur = None
        if "duration_s" in item:
            dur = _number(where, "duration_s", item["duration_s"])
            if not dur > 0.0:
                raise EventError(f"{where}: field 'duration_s' must be > 0, got {dur!r}")
        return Event(time_s, "fault", kind, target, value, dur, index)

    refuse("value", "duration_s")
    kind = check_kind("clear", item["clear"], allow_all=True)
    if kind == "all":
        refuse("signal")
        return Event(time_s, "clear", "all", index=index)
    return Event(time_s, "clear", kind, check_signal(kind, required=False), index=index)


def parse_events(items: Any, **vocabulary: Any) -> tuple[Event, ...]:
    """A list of event mappings -> Events sorted by time (equal times keep their order).

    ``vocabulary``: the keyword arguments of :func:`parse_event`. None or [] -> ().
    """
    if items is None:
        return ()
    if isinstance(items, (str, bytes, Mapping)) or not isinstance(items, Iterable):
        raise EventError(f"events: expected a list of events, got {type(items).__name__}")
    events = [item if isinstance(item, Event) else parse_event(item, i, **vocabulary)
              for i, item in enumerate(items)]
    return tuple(sorted(events, key=lambda e: e.time_s))


def bench_vocabulary(bench: str) -> dict[str, Any]:
    """parse_event's vocabulary of a bench from the plant registry (imports the model module)."""
    from .registry import plant_spec

    try:
        spec = plant_spec(bench)
    except ValueError as exc:
        raise EventError(str(exc)) from None
    module = import_module(spec.module)
    model_class = getattr(module, spec.model_class)
    return {
        "params_class": getattr(module, spec.params_class),
        "signal_names": tuple(model_class.signal_names),
        "startup_only": frozenset(getattr(model_class, "startup_only_parameters", ())),
        "supports_set": callable(getattr(model_class, "update_parameters", None)),
    }


def _layer_vocabulary(layer: Any) -> dict[str, Any]:
    inner = layer.model if isinstance(layer, FaultLayer) else layer
    return {
        "params_class": type(layer.params),
        "signal_names": tuple(layer.signal_names),
        "startup_only": frozenset(getattr(inner, "startup_only_parameters", ())),
        "supports_set": supports_parameter_changes(layer),
    }


def parse_scenario_events(items: Any, bench: str, duration_s: float | None = None) -> tuple[Event, ...]:
    """A scenario's ``events:`` list checked against the bench's parameters and signals."""
    if not items:
        if items not in (None, [], ()):
            raise EventError(f"events: expected a list of events, got {items!r}")
        return ()
    return parse_events(items, duration_s=duration_s, **bench_vocabulary(bench))


def events_to_json(events: Iterable[Event]) -> str:
    """The events as one JSON string (a list of scenario-file mappings): a ROS 2 string parameter."""
    return json.dumps([e.to_mapping() for e in events], allow_nan=False)


def events_from_json(text: str, **vocabulary: Any) -> tuple[Event, ...]:
    """Inverse of :func:`events_to_json`; EventError if the text is not a JSON list of events."""
    try:
        items = bounded_json.loads(text) if text.strip() else []
    except (AttributeError, ValueError) as exc:
        raise EventError(f"events: {exc}") from None
    return parse_events(items, **vocabulary)


#: Longest text ``parse_injection`` reads: one event is a few dozen characters.
INJECTION_MAX_CHARS = 4096
#: Deepest nesting of brackets ``parse_injection`` reads (an event needs two: {..[..]..}).
INJECTION_MAX_DEPTH = 8


def _scalar(text: str) -> Any:
    """A value of the ``key=value`` form: JSON (number, list, true, null) or else a plain word."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_injection(text: Any) -> dict[str, Any]:
    r"""One event typed at run time (the plant's ``inject`` parameter), as a mapping.

    Two forms, so that what a user types on the command line arrives intact:

    * ``fault=sensor_stuck signal=p1_pa duration_s=0.2`` (words ``key=value``;
      each value read as JSON where it is JSON, ``value=[-1,1]``, else as a word):
      ``ros2 param set /plant inject "fault=sensor_stuck signal=p1_pa"`` sends it as
      the string it is;
    * a JSON object, ``{"fault": "sensor_stuck", "signal": "p1_pa"}``, which
      ``ros2 param set`` reads as YAML first and so needs quoting as a YAML string:
      ``ros2 param set /plant inject "'{\"fault\": \"sensor_stuck\"}'"``.

    Any other text, an over-long one or one nested deeper than an event can be,
    raises EventError with the reason: what a user types is untrusted.
    """
    if not isinstance(text, str):
        raise EventError(f"inject: expected a string, got {type(text).__name__}")
    if len(text) > INJECTION_MAX_CHARS:
        raise EventError(f"inject: {len(text)} characters; one event takes at most {INJECTION_MAX_CHARS}")
    if bounded_json.nesting_depth(text, quotes="\"'") > INJECTION_MAX_DEPTH:
        raise EventError(f"inject: brackets nested deeper than {INJECTION_MAX_DEPTH}: not an event")
    stripped = text.strip()
    if stripped.startswith("{"):
        try:
            value = json.loads(stripped)
        except (json.JSONDecodeError, RecursionError) as exc:
            raise EventError(f"inject: not a JSON object ({exc})") from None
        if not isinstance(value, dict):
            raise EventError(f"inject: expected one event as a JSON object, got {type(value).__name__}")
        return value
    event: dict[str, Any] = {}
    for word in stripped.split():
        key, sep, value = word.partition("=")
        if not sep or not key:
            raise EventError(
                f"inject: {word!r} is not key=value; e.g. 'fault=sensor_stuck signal=p1_pa' or "
                f"'set={{\"supply_pressure_pa\": 5e6}}'"
            )
        if key in event:
            raise EventError(f"inject: {key!r} given twice")
        event[key] = _scalar(value)
    if not event:
        raise EventError("inject: empty; e.g. 'fault=sensor_stuck signal=p1_pa'")
    return event


# ------------------------------------------------------------------------ scheduling
class EventScheduler:
    """Applies events to a FaultLayer tick by tick and records what it did.

    Built before the run: every event is checked against the plant (names, signals,
    faults its layer can take), and the parameter changes are validated in time order
    on the plant's current parameters, so an inconsistent sequence fails at start-up
    with an EventError naming the event, not mid-run. Events may be
    :class:`Event` objects or mappings in the scenario-file form.
    """

    def __init__(self, events: Iterable[Any], layer: Any) -> None:
        self.layer = layer
        vocabulary = _layer_vocabulary(layer)
        self._vocabulary = vocabulary
        checked = [parse_event(e.to_mapping() if isinstance(e, Event) else e,
                               e.index if isinstance(e, Event) else i, **vocabulary)
                   for i, e in enumerate(events or ())]
        self._check(checked)
        self._events = tuple(sorted(checked, key=lambda e: e.time_s))
        self.reset()

    def _check(self, events: list[Event]) -> None:
        if any(e.action != "set" for e in events) and not isinstance(self.layer, FaultLayer):
            raise EventError("fault and clear events need the plant wrapped in a FaultLayer")
        params = self.layer.params
        for event in sorted(events, key=lambda e: e.time_s):
            if event.action == "set":
                try:
                    params = _params.replace(params, event.value)
                    _params.check_derivable(self._model(), params, event.value)
                except ValueError as exc:
                    raise EventError(f"{_where(event)} (time_s {event.time_s:g}): {exc}") from None

    def _model(self) -> Any:
        """What derives from the parameters: the model inside the fault layer."""
        return self.layer.model if isinstance(self.layer, FaultLayer) else self.layer

    def reset(self) -> None:
        """Every event pending again, no fault timers, empty history (the layer is reset apart)."""
        self._pending: list[Event] = list(self._events)
        self._times: list[float] = [e.time_s for e in self._pending]
        self._next = 0
        self._expiries: list[tuple[float, int, str, str, Event]] = []  # (at_s, token, kind, target, event)
        self._owner: dict[tuple[str, str], int] = {}
        self._token = 0
        #: every record returned by due(), in order
        self.history: list[dict[str, Any]] = []

    @property
    def events(self) -> tuple[Event, ...]:
        """All events given at construction, sorted by time."""
        return self._events

    def pending(self) -> tuple[Event, ...]:
        """Events not applied yet, in the order they will be."""
        return tuple(self._pending[self._next:])

    def check(self, event: Any) -> Event:
        """The event (an Event or a mapping) parsed and checked against the plant as it is now.

        EventError names what is wrong; nothing is scheduled.
        """
        if isinstance(event, Event):
            event = parse_event(event.to_mapping(), event.index, **self._vocabulary)
        else:
            event = parse_event(event, None, **self._vocabulary)
        if event.action != "set" and not isinstance(self.layer, FaultLayer):
            raise EventError("fault and clear events need the plant wrapped in a FaultLayer")
        if event.action == "set":
            try:
                _params.check_derivable(self._model(), _params.replace(self.layer.params, event.value), event.value)
            except ValueError as exc:
                raise EventError(f"{_where(event)}: {exc}") from None
        return event

    def add(self, event: Any) -> Event:
        """Schedule one more event (an Event or a mapping): applied by the next due() with t >= time_s.

        For changes that arrive during the run (e.g. over ROS); checked like the others.
        """
        event = self.check(event)
        at = bisect.bisect_right(self._times, event.time_s, lo=self._next)
        self._pending.insert(at, event)
        self._times.insert(at, event.time_s)
        return event

    def next_time_s(self) -> float:
        """When something is due next (a pending event or a fault's end), ``inf`` if nothing is.

        ``due(tick, t_s)`` does nothing while ``t_s + TIME_TOLERANCE_S < next_time_s()``:
        a loop may skip the call until then (and ask again after each call or ``add``).
        """
        at = self._expiries[0][0] if self._expiries else math.inf
        if self._next < len(self._times) and self._times[self._next] < at:
            at = self._times[self._next]
        return at

    def due(self, tick: int, t_s: float) -> list[dict[str, Any]]:
        """Apply what is due at this tick (before its state is measured); the records of what changed.

        First the faults whose ``duration_s`` has run out, then the events with
        ``time_s <= t_s`` in time order (equal times in list order).
        """
        limit = t_s + TIME_TOLERANCE_S
        if not (self._expiries and self._expiries[0][0] <= limit) and not (
            self._next < len(self._times) and self._times[self._next] <= limit
        ):
            return []
        records: list[dict[str, Any]] = []
        while self._expiries and self._expiries[0][0] <= limit:
            at_s, token, kind, target, origin = self._expiries.pop(0)
            if self._owner.get((kind, target)) != token:
                continue  # replaced or cleared by a later event meanwhile
            del self._owner[(kind, target)]
            for k, targets in self.layer.clear_fault(kind, target).items():
                for name, previous in targets.items():
                    record = _record(tick, t_s, origin, "clear", k, name, None, previous, origin.duration_s,
                                     "duration")
                    record["scheduled_time_s"] = at_s
                    records.append(record)
        while self._next < len(self._times) and self._times[self._next] <= limit:
            event = self._pending[self._next]
            self._next += 1
            try:
                records.extend(self._apply(event, tick, t_s))
            except ValueError as exc:
                # Checked when scheduled, an event can still be refused here: a change made
                # since (a run-time parameter set over ROS) may make it invalid. The run
                # goes on, and the refusal is on the record like any change.
                record = _record(tick, t_s, event, "skipped", None, None, None, None, None,
                                 f"{_where(event)} (time_s {event.time_s:g}) refused at tick {tick}: {exc}")
                records.append(record)
        self.history.extend(records)
        return records

    def _apply(self, event: Event, tick: int, t_s: float) -> list[dict[str, Any]]:
        layer = self.layer
        if event.action == "set":
            previous = layer.update_parameters(event.value)
            now = layer.params.to_mapping()
            return [_record(tick, t_s, event, "set", None, name, now[name], previous[name], None, "event")
                    for name in event.value]
        if event.action == "fault":
            assert event.kind is not None, "parse_event gives every fault event its kind"
            previous = layer.set_fault(event.kind, event.target, event.value)
            target = event.target if FAULT_KINDS[event.kind].sensor else layer.command_name
            assert target is not None, "set_fault refuses a sensor fault without its signal"
            value = layer.active_faults()[event.kind][target]
            key = (event.kind, target)
            self._owner.pop(key, None)
            if event.duration_s is not None:
                self._token += 1
                self._owner[key] = self._token
                item = (t_s + event.duration_s, self._token, event.kind, target, event)
                bisect.insort(self._expiries, item)
            return [_record(tick, t_s, event, "fault", event.kind, target, value, previous, event.duration_s,
                            "event")]
        cleared = layer.clear_fault(event.kind, event.target)
        records = []
        for kind, targets in cleared.items():
            for name, previous in targets.items():
                self._owner.pop((kind, name), None)
                records.append(_record(tick, t_s, event, "clear", kind, name, None, previous, None, "event"))
        if not records:  # nothing was active: still leave a trace of the event
            records.append(_record(tick, t_s, event, "clear", event.kind, event.target, None, None, None, "event"))
        return records


def _where(event: Event) -> str:
    return f"events[{event.index}]" if event.index is not None else "event"


def _record(tick: int, t_s: float, event: Event | None, action: str, kind: str | None, target: str | None,
            value: Any, previous: Any, duration_s: float | None, reason: str) -> dict[str, Any]:
    return {
        "tick": int(tick),
        "time_s": float(t_s),
        "scheduled_time_s": None if event is None else float(event.time_s),
        "event": None if event is None else event.index,
        "action": action,
        "kind": kind,
        "target": target,
        "value": _params.json_value(value),
        "previous": _params.json_value(previous),
        "duration_s": duration_s,
        "reason": reason,
    }
