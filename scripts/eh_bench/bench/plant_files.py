"""Plant parameter files outside the shipped presets: read one into a scenario, write one.

A plant parameter file is a ROS 2 parameter file for the node ``plant``, as the shipped
presets are (``/**/plant: ros__parameters: {preset, bench, ...}``), so ``ros2 run
eh_plant_sim plant_node --ros-args --params-file FILE`` takes it as it is.
``eh-bench run SCENARIO --plant-params FILE`` runs a scenario on it: the file's
parameters replace the scenario's preset, the scenario's own ``plant_overrides`` (the
conditions it states: initial position, payload schedule...) still apply on top, and
the run's ``preset`` is the file's. ``eh-bench identify`` writes such files
(:func:`write_plant_file`).
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from collections.abc import Mapping, Sequence
from typing import Any

from eh_plant_sim.presets import PRESETS
from eh_plant_sim.registry import plant_spec

from .scenarios import Scenario

#: what a preset name may be (eh_msgs_util.parameter_files' rule)
PRESET_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")


def read_plant_file(path: str | Path, bench: str | None = None) -> dict[str, Any]:
    """The file's flat parameters (``preset`` and ``bench`` kept), validated against its bench's model.

    ``bench``: the bench it must be for. Raises ValueError naming the file and what is wrong.
    """
    path = Path(path)
    mapping = PRESETS.read(path)
    file_bench = mapping.get("bench")
    if file_bench is None:
        raise ValueError(f"{path}: names no bench (a plant parameter file has 'bench: <bench>')")
    if bench is not None and file_bench != bench:
        raise ValueError(f"{path}: is for bench {file_bench!r}, the scenario runs {bench!r}")
    try:
        plant_spec(str(file_bench)).build(mapping)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return mapping


def scenario_with_plant_file(scenario: Scenario, path: str | Path) -> Scenario:
    """``scenario`` on the plant of ``path`` (module docstring)."""
    mapping = read_plant_file(path, scenario.bench)
    name = str(mapping.get("preset") or Path(path).stem)
    overrides = {k: v for k, v in mapping.items() if k not in ("preset", "bench")}
    overrides.update(scenario.plant_overrides)
    overrides["preset"] = name  # the plant node's informational `preset`, and the runs' metrics
    return dataclasses.replace(scenario, plant_overrides=overrides)


def yaml_value(value: Any) -> str:
    """A value as both PyYAML (YAML 1.1) and the ROS 2 parser read it: floats with a '.' and a signed exponent."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"a parameter file cannot hold {value!r}")
        text = repr(value)
        if "e" in text:
            mantissa, exponent = text.split("e")
            if "." not in mantissa:
                mantissa += ".0"
            if exponent[0] not in "+-":
                exponent = "+" + exponent
            return f"{mantissa}e{exponent}"
        return text
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(yaml_value(v) for v in value) + "]"
    text = str(value)
    if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.\-]*", text) and text.lower() not in ("true", "false", "null", "yes", "no",
                                                                                   "on", "off", "~"):
        return text
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def write_plant_file(path: str | Path, name: str, bench: str, parameters: Mapping[str, Any],
                     comments: Mapping[str, str] | None = None, header: Sequence[str] = ()) -> Path:
    """Write a plant parameter file ``/**/plant: ros__parameters: {preset: name, bench, parameters}``.

    Every parameter of the bench's model is written (``parameters`` over the model's
    defaults), in the model's order, each with its ``comments`` entry; the result is
    read back and checked before it is left in place.
    """
    if not PRESET_NAME.match(name):
        raise ValueError(f"invalid preset name {name!r}: letters, digits, '_', '.' and '-', not starting with "
                         f"'.' or '-'")
    path = Path(path)
    full = plant_spec(bench).build({k: v for k, v in parameters.items() if k not in ("preset", "bench")})
    values = full.params.to_mapping()
    lines = [f"# {line}" if line else "#" for line in header]
    lines += ["# ROS 2 parameter file for the plant node (ros2 run eh_plant_sim plant_node --ros-args",
              "# --params-file THIS_FILE), and for `eh-bench run SCENARIO --plant-params THIS_FILE`.",
              "/**/plant:", "  ros__parameters:", f"    preset: {name}",
              f"    bench: {bench}   # the plant model this file configures (eh_plant_sim.registry)"]
    for key, value in values.items():
        note = (comments or {}).get(key)
        lines.append(f"    {key}: {yaml_value(value)}" + (f"   # {note}" if note else ""))
    text = "\n".join(lines) + "\n"
    tmp = path.with_name(f".{path.name}.tmp")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text(text)
    try:
        back = read_plant_file(tmp, bench)
        for key, value in values.items():
            got = back.get(key)
            if isinstance(value, float) and not (isinstance(got, float) and got == value):
                raise ValueError(f"{path}: {key} reads back as {got!r}, written {value!r}")
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
