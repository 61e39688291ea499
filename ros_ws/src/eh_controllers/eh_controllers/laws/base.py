"""The control-law contract (docs/ARCHITECTURE.md, "Control law").

A law is a plain Python object, no rclpy: the controller node (or the in-process
simulation) calls ``update`` once per tick with the state measured at t_k and
holds the returned command over [t_k, t_k + dt].  A law gets only its own
configuration (nominal parameters, bounds, gains), never the plant's parameters.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Any, Mapping

from ..trajectories import ReferenceSample

__all__ = ["ControlLaw", "ReferenceSample", "clip", "known_fields", "fields_mapping"]

#: Keys a law's parameter mapping may carry that name things rather than configure it.
RESERVED_KEYS = ("law", "preset")


def known_fields(params_class: type, mapping: Mapping[str, Any]) -> dict[str, Any]:
    """The values of ``mapping`` for the fields of the dataclass ``params_class``.

    Every law's configuration goes through here, so an unknown or misspelt name is
    refused the same way everywhere: named, with the closest known name as a hint.
    """
    name = params_class.__name__
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{name}.from_mapping: expected a mapping, got {type(mapping).__name__}")
    names = [f.name for f in dataclasses.fields(params_class)]
    unknown = [k for k in mapping if k not in names and k not in RESERVED_KEYS]
    if unknown:
        hints = []
        for key in unknown:
            close = difflib.get_close_matches(str(key), names, n=1)
            hints.append(f"{key!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise ValueError(
            f"unknown parameter name(s) for {name}: {', '.join(hints)}; known names: {', '.join(sorted(names))}"
        )
    return {k: v for k, v in mapping.items() if k in names}


def fields_mapping(params: Any) -> dict[str, Any]:
    """A law's parameter dataclass as a flat ``{name: value}`` dict, tuples as lists."""
    out = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def clip(value: float, lo: float, hi: float) -> float:
    """Clamp ``value`` to [lo, hi] (plain floats, no numpy)."""
    if value < lo:
        return lo
    if value > hi:
        return hi
    return value


class ControlLaw:
    """Base class of every control law.

    Subclasses set the class attributes and implement ``reset`` and ``update``.
    ``estimates``/``estimate_bounds`` default to empty (a non-adaptive law).
    """

    name: str = ""
    required_signals: tuple[str, ...] = ()
    command_name: str = ""
    command_limits: tuple[float, float] = (-math.inf, math.inf)

    def reset(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def update(
        self,
        t_s: float,
        signals: Mapping[str, float],
        ref: ReferenceSample,
        dt_s: float,
    ) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def estimates(self) -> dict[str, float]:
        return {}

    def estimate_values(self) -> tuple[float, ...]:
        """The values of ``estimates()``, in its order, without building the dict (once per tick)."""
        return tuple(self.estimates().values())

    def estimate_bounds(self) -> dict[str, tuple[float, float]]:
        return {}

    def config_mapping(self) -> dict[str, Any]:
        """Flat, JSON-serialisable configuration of the law (for ``bench/controller_info``)."""
        return {}

    def describe(self) -> dict[str, Any]:
        """Everything ``bench/controller_info`` publishes about the law."""
        return {
            "law": self.name,
            "required_signals": list(self.required_signals),
            "command_name": self.command_name,
            "command_limits": list(self.command_limits),
            "parameters": self.config_mapping(),
            "estimate_bounds": {k: [lo, hi] for k, (lo, hi) in self.estimate_bounds().items()},
        }

    # helper for subclasses: a clear error naming the missing or non-finite signals
    def _signal_error(self, signals: Mapping[str, float]) -> ValueError:
        missing = [n for n in self.required_signals if n not in signals]
        if missing:
            return ValueError(f"{self.name}: missing signal(s) {missing}; required {list(self.required_signals)}")
        bad = []
        for n in self.required_signals:
            try:
                if not math.isfinite(float(signals[n])):
                    bad.append(n)
            except (TypeError, ValueError):
                bad.append(n)
        if bad:
            return ValueError(f"{self.name}: non-finite or non-numeric signal(s) {bad}")
        return ValueError(f"{self.name}: the command is not finite for signals {dict(signals)!r}")
