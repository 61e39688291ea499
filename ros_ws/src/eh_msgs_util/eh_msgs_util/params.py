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

"""Parameter dataclasses with validated, described fields: plant models and control laws alike.

A parameter class is a frozen ``dataclass`` whose fields are declared with
:func:`param`: default value, allowed range (or choices, or size and entry range
of a numeric list), unit, one-line description, and whether it may change while
running. It gets

* range checks on construction (``__post_init__`` calls :func:`validate_fields`),
* :func:`from_mapping`: build from a flat mapping (a ROS 2 parameter dict or a YAML
  preset), rejecting unknown names, wrong types and out-of-range values with a
  ``ValueError`` that names the parameter and the allowed range; missing names take
  their defaults,
* :func:`to_mapping`: the flat ``{name: value}`` dict (JSON/YAML/ROS friendly: lists
  for numeric sequences),
* :func:`replace`: a validated copy with some values changed (run-time parameter
  changes go through it: the same errors as at start-up), and
  :func:`replace_while_running`, which also refuses the start-up-only parameters,
* :func:`install`: such a copy put in place of a running object's parameters (a
  plant model's or a control law's), re-derived, and rolled back on failure,
* :func:`check_names` / :func:`check_field`: the unknown-name error of
  ``from_mapping`` and the type/range check of one value, for callers that validate
  a change before they have the whole mapping (scenario event files),
* :func:`check_less` / :func:`check_within`: relations between parameters, for a
  class's ``__post_init__`` (a nominal value inside its ``[lo, hi]`` parameter is
  declared instead, ``range_of=``),
* :func:`parameter_facts`: what a ROS 2 ``rcl_interfaces/msg/ParameterDescriptor``
  says about one field, as plain data (:mod:`eh_msgs_util.parameter_descriptors`
  builds the messages).

Run-time changes: ``runtime`` defaults to True, as a plant model's parameters may
all change while it runs except those its ``reset()`` alone reads. A class that
supports live changes recomputes everything it derives from its parameters
(``_derive()``), so the only parameters that cannot change live are those that
act once, at start-up (initial state and estimates, seeds, names) and those the
state is defined on (its size, a law's projection boxes or basis). Those are
declared ``runtime=False`` (ROS: ``read_only``).

Units: every name ends in its unit (``mass_kg``, ``bulk_modulus_pa``,
``lambda_per_s``), read by :func:`unit_of`; a name whose unit its suffix cannot
spell (``h_gain``, a damping ratio named ``..._damping``) gives ``unit=``
(``"1"``: dimensionless).

No rclpy import: pure Python, used by models, laws, nodes and the offline tools alike.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import functools
import math
import numbers
import typing
from collections.abc import Mapping
from typing import Any, Protocol, TypeGuard, TypeVar

__all__ = [
    "RESERVED_KEYS",
    "param",
    "validate_fields",
    "from_mapping",
    "to_mapping",
    "replace",
    "replace_while_running",
    "install",
    "instance_of",
    "json_value",
    "startup_only_names",
    "check_names",
    "unknown_name_error",
    "check_field",
    "check_less",
    "check_within",
    "range_text",
    "unit_of",
    "describe",
    "ParameterFacts",
    "parameter_facts",
]

#: Keys that may appear in a preset/parameter mapping but are not physical
#: parameters of the model (the preset's own name, the bench it is for). ``from_mapping``
#: ignores them; a parameter class may name its own set as ``reserved_keys``.
RESERVED_KEYS = frozenset({"preset", "bench"})

T = TypeVar("T")

_TYPES = {"float": float, "int": int, "bool": bool, "str": str, "tuple": tuple}

_np_bool: type  # numpy.bool_, or bool itself without numpy: one name for either class
try:  # numpy bools are not bool subclasses
    from numpy import bool_ as _np_bool
except ImportError:  # pragma: no cover
    _np_bool = bool


def param(
    default: Any,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    doc: str = "",
    unit: str | None = None,
    choices: tuple[str, ...] | None = None,
    size: int | None = None,
    ordered: bool = False,
    range_of: str | None = None,
    runtime: bool = True,
    empty: bool = False,
) -> Any:
    """Declare a dataclass field with a default, an allowed range, a unit and a description.

    Numbers (``float``, ``int``) and the entries of a numeric sequence
    (``tuple[float, ...]``): ``lo``/``hi`` are inclusive unless ``lo_open``/``hi_open``;
    ``None`` = no bound on that side, ``-math.inf``/``math.inf`` = the same, said on
    purpose (the value must be finite either way).

    Strings: ``choices``, the allowed values; without them any non-empty string, or any
    string at all with ``empty=True`` (a setting whose empty value means "none", such as
    a node's list of scheduled events).

    Sequences: ``size`` entries (``None``: any number, a check across fields sets it);
    ``ordered``: a ``[lo, hi]`` pair with lo <= hi; ``range_of``: such a pair bounding
    the field named, whose value must lie inside it (implies ``size=2, ordered=True``).

    ``unit``: when the name's suffix does not spell it (see :func:`unit_of`); ``"1"``
    for a dimensionless number. ``runtime``: may change while running (module doc).
    """
    if range_of is not None:
        size, ordered = 2, True
    if ordered and size != 2:
        raise TypeError("param(ordered=True) is for [lo, hi] pairs: size=2")
    if choices is not None and default not in choices:
        raise TypeError(f"param: default {default!r} is not one of the choices {choices!r}")
    if size is not None and (not isinstance(default, tuple) or len(default) != size):
        raise TypeError(f"param(size={size}): the default must be a tuple of {size} numbers, got {default!r}")
    return dataclasses.field(
        default=default,
        metadata={
            "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "doc": doc, "unit": unit,
            "choices": None if choices is None else tuple(choices), "size": size, "ordered": ordered,
            "range_of": range_of, "runtime": runtime, "empty": empty,
        },
    )


@functools.cache
def _field_types(cls: type) -> dict[str, type]:
    # Resolving the annotations (typing.get_type_hints) evaluates each one: cached per class,
    # since every build of a parameter set (every in-process run of a sweep) asks.
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        t = hints.get(f.name, f.type)
        if isinstance(t, str):
            t = _TYPES[t]
        out[f.name] = typing.get_origin(t) or t  # tuple[float, ...] -> tuple
    return out


def _finite_bound(bound: float | None) -> TypeGuard[float]:
    return bound is not None and math.isfinite(bound)


def range_text(name: str, meta: Mapping[str, Any]) -> str:
    """Human-readable allowed range of a field, e.g. ``0 < volume_1_m3 <= 1``."""
    choices = meta.get("choices")
    if choices is not None:
        return f"{name} one of {', '.join(repr(c) for c in choices)}"
    lo, hi = meta.get("lo"), meta.get("hi")
    if not _finite_bound(lo) and not _finite_bound(hi):
        return f"{name} finite"
    parts = []
    if _finite_bound(lo):
        parts.append(f"{lo:g} {'<' if meta.get('lo_open') else '<='} ")
    parts.append(name)
    if _finite_bound(hi):
        parts.append(f" {'<' if meta.get('hi_open') else '<='} {hi:g}")
    return "".join(parts)


def _check_number(name: str, value: Any, typ: type, meta: Mapping[str, Any]) -> Any:
    """Type-check (with int -> float promotion) and range-check one number."""
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(
                f"parameter {name!r}: expected a number (float), got {type(value).__name__} {value!r}"
            )
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"parameter {name!r}: must be finite, got {value!r}; allowed {range_text(name, meta)}")
    else:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ValueError(f"parameter {name!r}: expected an integer, got {type(value).__name__} {value!r}")
        value = int(value)
    lo, hi = meta.get("lo"), meta.get("hi")
    bad = False
    if lo is not None:
        bad |= value <= lo if meta.get("lo_open") else value < lo
    if hi is not None:
        bad |= value >= hi if meta.get("hi_open") else value > hi
    if bad:
        raise ValueError(f"parameter {name!r} = {value!r} out of range: allowed {range_text(name, meta)}")
    return value


def _check_sequence(name: str, value: Any, meta: Mapping[str, Any]) -> tuple[float, ...]:
    """A list of numbers (any sequence but a string or a mapping) -> a tuple of checked floats."""
    size = meta.get("size")
    count = "" if size is None else f"{size} "
    if (
        isinstance(value, (str, bytes, Mapping))
        or not hasattr(value, "__len__")
        or (size is not None and len(value) != size)
    ):
        raise ValueError(f"parameter {name!r}: expected a list of {count}numbers, got {value!r}")
    items = tuple(_check_number(f"{name}[{i}]", v, float, meta) for i, v in enumerate(value))
    if meta.get("ordered") and items[0] > items[1]:
        raise ValueError(f"parameter {name!r}: lower bound {items[0]!r} > upper bound {items[1]!r}")
    return items


def _check_value(name: str, value: Any, typ: type, meta: Mapping[str, Any]) -> Any:
    """Type-check (with int -> float and list -> tuple promotion) and range-check one value."""
    if typ is bool:
        if not isinstance(value, (bool, _np_bool)):
            raise ValueError(f"parameter {name!r}: expected a bool, got {type(value).__name__} {value!r}")
        return bool(value)
    if typ is str:
        if not isinstance(value, str):
            raise ValueError(f"parameter {name!r}: expected a string, got {type(value).__name__} {value!r}")
        choices = meta.get("choices")
        if choices is not None and value not in choices:
            raise ValueError(f"parameter {name!r} = {value!r}: allowed {list(choices)}")
        if choices is None and not value and not meta.get("empty"):
            raise ValueError(f"parameter {name!r}: expected a non-empty string, got {value!r}")
        return value
    if typ is tuple:
        return _check_sequence(name, value, meta)
    return _check_number(name, value, typ, meta)


def validate_fields(obj: Any) -> None:
    """Check every field of a dataclass instance against its declared type and range.

    Call from ``__post_init__``; int values of float fields (and lists of sequence
    fields) are promoted in place. Then each ``range_of`` pair must contain the value
    of the field it bounds.
    """
    # Held as a plain ``type``: mypy takes a ``type[T]`` (or ``type[Any]``) to be neither Hashable, as the
    # cache's key must be, nor a dataclass.
    params_class: type = type(obj)
    types = _field_types(params_class)
    fields = dataclasses.fields(obj)
    for f in fields:
        old = getattr(obj, f.name)
        value = _check_value(f.name, old, types[f.name], f.metadata)
        if value is not old:
            object.__setattr__(obj, f.name, value)
    for f in fields:
        bounded = f.metadata.get("range_of")
        if bounded:
            lo, hi = getattr(obj, f.name)
            value = getattr(obj, bounded)
            if not lo <= value <= hi:
                raise ValueError(
                    f"parameter {bounded!r} = {value!r} lies outside its range {f.name!r} = [{lo!r}, {hi!r}]"
                )


def from_mapping(cls: type[T], mapping: Mapping[str, Any]) -> T:
    """Build ``cls`` from a flat mapping; unknown names / wrong types / bad ranges -> ValueError."""
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{cls.__name__}.from_mapping: expected a mapping, got {type(mapping).__name__}")
    reserved = getattr(cls, "reserved_keys", RESERVED_KEYS)
    params_class: type = cls  # as in validate_fields
    types = _field_types(params_class)
    metas = {f.name: f.metadata for f in dataclasses.fields(params_class)}
    check_names(cls, [key for key in mapping if key not in reserved])
    kwargs = {}
    for key, value in mapping.items():
        if key in reserved:
            continue
        kwargs[key] = _check_value(key, value, types[key], metas[key])
    return cls(**kwargs)


def _with_hint(name: Any, known: list[str]) -> str:
    close = difflib.get_close_matches(str(name), known, n=1)
    return f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else "")


def unknown_name_error(name: Any, known: Any) -> str:
    """The message for one unknown parameter name: what it is not, and the closest known name."""
    return f"unknown parameter {_with_hint(name, sorted(known))}"


def check_names(cls: type, names: Any) -> None:
    """Raise a ValueError naming every name in ``names`` that is not a field of ``cls`` (with a hint)."""
    known = [f.name for f in dataclasses.fields(cls)]
    unknown = [name for name in names if name not in known]
    if unknown:
        raise ValueError(
            f"unknown parameter name(s) for {cls.__name__}: {', '.join(_with_hint(k, known) for k in unknown)}; "
            f"known names: {', '.join(sorted(known))}"
        )


def check_field(cls: type, name: str, value: Any) -> Any:
    """Type- and range-check one value of field ``name`` of ``cls`` on its own.

    Checks across fields (``__post_init__``, ``range_of``, a size set by another
    field) need the whole mapping: use :func:`from_mapping` or :func:`replace` for those.
    """
    check_names(cls, [name])
    meta = {f.name: f.metadata for f in dataclasses.fields(cls)}[name]
    return _check_value(name, value, _field_types(cls)[name], meta)


def check_less(lo_name: str, lo: float, hi_name: str, hi: float) -> None:
    """Raise a ValueError unless ``lo < hi``: a lower limit below its upper limit (across two values)."""
    if not lo < hi:
        raise ValueError(f"parameters {lo_name!r} = {lo!r}, {hi_name!r} = {hi!r}: need {lo_name} < {hi_name}")


def check_within(name: str, value: float, lo_name: str, lo: float, hi_name: str, hi: float) -> None:
    """Raise a ValueError unless ``lo <= value <= hi``, the bounds being the values of other parameters."""
    if not lo <= value <= hi:
        raise ValueError(
            f"parameter {name!r} = {value!r} out of range: allowed "
            f"{lo_name} ({lo:g}) <= {name} <= {hi_name} ({hi:g})"
        )


def replace(obj: T, changes: Mapping[str, Any]) -> T:
    """A copy of parameter instance ``obj`` with ``changes`` applied, validated like at start-up.

    ``type(obj).from_mapping({**to_mapping(obj), **changes})``: unknown names (the
    reserved ``preset`` included), wrong types, values out of range and violated
    relations between fields raise the ValueError ``from_mapping`` raises. ``obj``
    itself is never changed.
    """
    if not isinstance(changes, Mapping):
        raise ValueError(f"{type(obj).__name__}: parameter changes must be a mapping, got {type(changes).__name__}")
    cls = type(obj)
    check_names(cls, list(changes))
    merged = {**to_mapping(obj), **changes}
    build = getattr(cls, "from_mapping", None)  # the class's own, if it has one
    return build(merged) if callable(build) else from_mapping(cls, merged)


def startup_only_names(cls: type) -> frozenset[str]:
    """The fields of ``cls`` declared ``runtime=False``: they act only at start-up."""
    return frozenset(f.name for f in dataclasses.fields(cls) if f.metadata.get("runtime", True) is False)


def replace_while_running(obj: T, changes: Mapping[str, Any]) -> T:
    """:func:`replace` for a change while running: start-up-only parameters are refused too.

    Such a parameter would take effect only at the next start, so accepting it would
    silently do nothing; the error says so. On any error ``obj`` stays what it was.
    """
    if not isinstance(changes, Mapping):
        raise ValueError(
            f"{type(obj).__name__}: parameter changes must be a mapping of names to values, "
            f"got {type(changes).__name__}"
        )
    cls = type(obj)
    check_names(cls, list(changes))
    fixed = sorted(set(changes) & startup_only_names(cls))
    if fixed:
        raise ValueError(
            f"parameter(s) {', '.join(repr(n) for n in fixed)} of {cls.__name__} act only at start-up "
            f"and cannot be changed while running; restart with the new value"
        )
    return replace(obj, changes)


class _Derived(Protocol):
    """An object that runs on parameters: a plant model or a control law, as :func:`install` needs it."""

    params: Any

    def _derive(self) -> None: ...


def instance_of(params_class: type[T], params: T | None) -> T:
    """``params``, or ``params_class()`` for None: what a model or a law is built with.

    Anything else is a TypeError naming both classes: a law handed a plant's
    parameters, say, fails here and not somewhere in its first tick.
    """
    if params is None:
        return params_class()
    if not isinstance(params, params_class):
        raise TypeError(f"params must be {params_class.__name__}, got {type(params).__name__}")
    return params


def json_value(value: Any) -> Any:
    """A parameter value as the events' JSON records carry it: numpy scalars as Python numbers, tuples as lists."""
    if isinstance(value, (list, tuple)):
        return [json_value(v) for v in value]
    if isinstance(value, (bool, str)) or value is None:
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float) or hasattr(value, "__float__"):
        return float(value)
    return value


def install(owner: _Derived, new: Any, changes: Mapping[str, Any]) -> dict[str, Any]:
    """Make ``new`` the parameters of ``owner`` while it runs; return the previous values of ``changes``.

    ``new`` is the validated copy (:func:`replace` or :func:`replace_while_running`
    of ``owner.params`` with ``changes``). It replaces ``owner.params`` and
    ``owner._derive()`` recomputes everything derived from it; the state is not
    touched. Should ``_derive()`` raise, the old parameters are put back and derived
    again before the error propagates: on any error nothing changes.
    """
    old = owner.params
    current = old.to_mapping()
    previous = {name: current[name] for name in changes}
    owner.params = new
    try:
        owner._derive()
    except BaseException as exc:
        owner.params = old
        owner._derive()
        if isinstance(exc, ArithmeticError):
            raise _underivable(changes, exc) from None
        raise
    return previous


def check_derivable(owner: _Derived, new: Any, changes: Mapping[str, Any]) -> None:
    """Derive what ``owner`` derives from ``new`` on a copy of it; ValueError if that fails.

    :func:`install` without touching ``owner``, for a change checked when it is asked for
    and applied later: every value can be within its range while a constant derived from
    them is not computable (a frequency so small that its square is 0 divides by zero).
    """
    trial = copy.deepcopy(owner)
    trial.params = new
    try:
        trial._derive()
    except ArithmeticError as exc:
        raise _underivable(changes, exc) from None


def _underivable(changes: Mapping[str, Any], exc: ArithmeticError) -> ValueError:
    values = ", ".join(f"{name} = {value!r}" for name, value in changes.items())
    return ValueError(f"{values}: the constants derived from the parameters cannot be computed ({exc})")


def to_mapping(obj: Any) -> dict[str, Any]:
    """Flat ``{name: value}`` dict of a parameter dataclass instance, sequences as lists."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def describe(cls: type) -> list[tuple[str, Any, str, str]]:
    """(name, default, allowed range, description) for each field: for docs and --help."""
    return [
        (f.name, f.default, range_text(f.name, f.metadata), f.metadata.get("doc", ""))
        for f in dataclasses.fields(cls)
    ]


# --------------------------------------------------------------------------- units

#: The unit each name suffix spells (the project's names: quantity, then unit, in
#: snake case). Matched on whole ``_``-separated tokens, the longest suffix first.
_UNIT_SUFFIXES = {
    "m": "m", "m2": "m^2", "m3": "m^3", "kg": "kg", "s": "s", "n": "N", "pa": "Pa", "k": "K",
    "v": "V", "mv": "mV", "hz": "Hz", "rad": "rad", "rpm": "r/min", "bits": "bit", "ratio": "1",
    "m_s": "m/s", "m_s2": "m/s^2", "rad_s": "rad/s", "kg_s": "kg/s", "m3_s": "m^3/s", "l_min": "L/min",
    "n_m": "N/m", "n_s_m": "N s/m", "j_kg_k": "J/(kg K)", "m3_rev": "m^3/rev",
    "m3_s_pa": "m^3/(s Pa)", "m3_s_v_sqrtpa": "m^3/(s V Pa^0.5)", "rpm_mv": "(r/min)/mV",
    "per_s": "1/s", "per_s2": "1/s^2", "per_m": "1/m",
}
_LONGEST_SUFFIX = max(len(suffix.split("_")) for suffix in _UNIT_SUFFIXES)


def unit_of(name: str, meta: Mapping[str, Any]) -> str:
    """The unit of a field: its declared ``unit``, else the one its name ends in; "" if neither."""
    declared = meta.get("unit")
    if declared is not None:
        return declared
    tokens = name.split("_")
    for count in range(min(_LONGEST_SUFFIX, len(tokens) - 1), 0, -1):  # keep a token for the quantity
        unit = _UNIT_SUFFIXES.get("_".join(tokens[-count:]))
        if unit is not None:
            return unit
    return ""


# --------------------------------------------------------------------------- ROS 2 parameter descriptors


@dataclasses.dataclass(frozen=True)
class ParameterFacts:
    """What a ROS 2 ``rcl_interfaces/msg/ParameterDescriptor`` says about one parameter.

    ``parameter_type`` is the ROS parameter type by name ("bool", "integer", "double",
    "string", "double_array"). A range is given only where ROS can check it exactly: a scalar's
    closed, finite bounds (``(from_value, to_value, step)``, step 0 = any value; an
    integer's open bound is the closed one next to it); everything else the
    validator enforces is said in ``additional_constraints``.
    """

    name: str
    parameter_type: str
    description: str
    additional_constraints: str
    read_only: bool
    floating_point_range: tuple[float, float, float] | None
    integer_range: tuple[int, int, int] | None


_ROS_TYPES = {bool: "bool", int: "integer", float: "double", str: "string", tuple: "double_array"}


def _closed_range(meta: Mapping[str, Any]) -> tuple[float, float] | None:
    lo, hi = meta.get("lo"), meta.get("hi")
    if _finite_bound(lo) and _finite_bound(hi) and not meta.get("lo_open") and not meta.get("hi_open"):
        return lo, hi
    return None


def _integer_range(meta: Mapping[str, Any]) -> tuple[int, int] | None:
    lo, hi = meta.get("lo"), meta.get("hi")
    if not (_finite_bound(lo) and _finite_bound(hi)):
        return None
    first = math.floor(lo) + 1 if meta.get("lo_open") else math.ceil(lo)
    last = math.ceil(hi) - 1 if meta.get("hi_open") else math.floor(hi)
    return first, last


def parameter_facts(cls: type, name: str, startup_only: frozenset[str] | set[str] = frozenset()) -> ParameterFacts:
    """The :class:`ParameterFacts` of field ``name`` of the parameter class ``cls``.

    ``startup_only``: names to report read-only besides those declared ``runtime=False``
    (a plant model's ``startup_only_parameters``).
    """
    check_names(cls, [name])
    meta = {f.name: f.metadata for f in dataclasses.fields(cls)}[name]
    typ = _field_types(cls)[name]
    unit = unit_of(name, meta)
    doc = meta.get("doc", "")
    description = f"{doc} [{unit}]" if unit else doc
    floating = integer = None
    constraints = []
    if typ is float:
        closed = _closed_range(meta)
        if closed is not None:
            floating = (float(closed[0]), float(closed[1]), 0.0)
        else:
            constraints.append(range_text(name, meta))
    elif typ is int:
        bounds = _integer_range(meta)
        if bounds is not None:
            integer = (bounds[0], bounds[1], 0)
        else:
            constraints.append(range_text(name, meta))
    elif typ is str:
        choices = meta.get("choices")
        if choices:
            constraints.append(f"one of {', '.join(repr(c) for c in choices)}")
        elif not meta.get("empty"):
            constraints.append("non-empty")
    elif typ is tuple:
        size = meta.get("size")
        constraints.append(f"{size} entries" if size is not None else "any number of entries")
        constraints.append(f"each {range_text(name + '[i]', meta)}")
        if meta.get("range_of"):
            constraints.append(f"[lo, hi] with lo <= hi containing {meta['range_of']}")
        elif meta.get("ordered"):
            constraints.append("[lo, hi] with lo <= hi")
    return ParameterFacts(
        name=name,
        parameter_type=_ROS_TYPES[typ],
        description=description,
        additional_constraints="; ".join(constraints),
        read_only=meta.get("runtime", True) is False or name in startup_only,
        floating_point_range=floating,
        integer_range=integer,
    )
