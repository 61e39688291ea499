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

"""Controller names -> control-law factory + configuration preset.

``make_law(name, overrides)`` builds the law from its preset (a ROS 2 parameter
file in ``eh_controllers/config``, see :mod:`eh_controllers.presets`), then the
name's own overrides, then the caller's ``overrides`` (e.g. the node's ROS
parameters), validated by the law's ``from_mapping``.

Names: ``asmc`` (Guan & Pan 2008, bench-tuned), ``asmc-noadapt`` (same, all
Gamma = 0), ``asmc-paper`` (the paper's lambda, h, B1, B2 and physics-rescaled rates,
no valve or filter-lag compensation: the reference point of docs/controllers/guan2008_asmc.md);
``fat-amssc`` and ``fat-amssc-paper`` (Huang & Tsai 2008, bench-tuned and with the
paper's gains); ``absmc-dz`` (Wang et al. 2022 with its smooth dead-zone inverse) and
``pid`` (the baseline it is compared with); ``excitation``, not a controller but the
instrument of the plant-only frequency-response test (``TEST_INSTRUMENTS``: the matrix
does not rank it). ``eh-bench list`` shows them all.

Each controller also declares what it needs, so that it is run only where it can
work (``eh-bench matrix``): the signals its law reads (the law's
``required_signals``), the kinds of actuator it can drive (``actuators``), and
its nominal plant parameters and gains for each bench it has been set up for
(``tunings``: bench -> preset). A law built for a bench other than its home bench
starts from that bench's tuning preset.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Callable, Mapping
from typing import Any

from .laws.base import RESERVED_KEYS, ControlLaw
from .laws.excitation import ExcitationLaw
from .laws.guan2008_asmc import PAPER_GAMMA, PAPER_THETA_B_SCALE, Guan2008AdaptiveSlidingLaw
from .laws.huang2008_fat_amssc import PAPER_GAINS as HUANG2008_PAPER_GAINS, Huang2008FatAmsscLaw
from .laws.pid import PidLaw
from .laws.wang2022_absmc_dz import Wang2022AbsmcDzLaw

__all__ = [
    "ALL_ACTUATORS", "PROPORTIONAL_VALVE", "PUMP_MOTOR", "SERVO_VALVE", "ControllerSpec", "CONTROLLERS",
    "TEST_INSTRUMENTS", "controller_names", "controller_spec", "make_law", "preset_mapping", "tuning_preset",
]

#: Actuator kinds of the benches (eh_plant_sim.registry.PlantSpec.actuator).
SERVO_VALVE = "servo_valve"                # valve_cylinder: 4/3 servo valve, +-10 V, flow ~ u sqrt(dp)
PROPORTIONAL_VALVE = "proportional_valve"  # pneumatic_cylinder: 5/3 proportional valve, 0..10 V, null 5 V
PUMP_MOTOR = "pump_motor"                  # pump_cylinder: servo motor + fixed pump, dead-zone in the command
ALL_ACTUATORS = (SERVO_VALVE, PROPORTIONAL_VALVE, PUMP_MOTOR)


@dataclass(frozen=True)
class ControllerSpec:
    name: str
    law_factory: Callable[[Mapping[str, Any]], ControlLaw]
    preset: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""
    bench: str = "valve_cylinder"  # home bench: the one of its paper
    law: str = ""  # the preset's ``law`` value, checked against a parameter file's ``law``
    #: actuator kinds the law can drive (a model-based law: the one its model describes)
    actuators: tuple[str, ...] = (SERVO_VALVE,)
    #: bench -> preset holding the law's nominal plant parameters and gains for that bench;
    #: the home bench's is ``preset`` (with ``overrides``), whether listed or not
    tunings: Mapping[str, str] = field(default_factory=dict)
    #: why the controller has no tuning for other benches (shown when a pairing is skipped)
    tuning_note: str = ""

    @property
    def required_signals(self) -> tuple[str, ...]:
        """The state signals the law reads (its class's ``required_signals``)."""
        # the factory is the law class's from_mapping, bound to the class: a Callable does not type __self__
        return tuple(self.law_factory.__self__.required_signals)  # type: ignore[attr-defined]

    @property
    def benches(self) -> tuple[str, ...]:
        """Benches it has nominal parameters for: home bench first."""
        return (self.bench, *(b for b in self.tunings if b != self.bench))

    def preset_for(self, bench: str | None) -> str:
        """The preset of its tuning for ``bench`` (None: the home bench)."""
        if bench is None or bench == self.bench:
            return self.preset
        try:
            return self.tunings[bench]
        except KeyError:
            reason = f" ({self.tuning_note})" if self.tuning_note else ""
            raise ValueError(
                f"controller {self.name!r} has no tuning for bench {bench!r}; it has {', '.join(self.benches)}{reason}"
            ) from None


#: the paper's sec. 4 gains where the bench preset differs (Gamma2 only rescaled by 1/c^2)
_PAPER_OVERRIDES = {
    "lambda_per_s": 6.0,
    "h_gain": 20.0,
    "b1_m": 0.7,
    "b2_m": 0.7,
    "gamma_theta_b": [g / PAPER_THETA_B_SCALE**2 for g in PAPER_GAMMA["gamma_theta_b"]],
    "valve_inverse_hz": 0.0,
    "measurement_lag_s": 0.0,
}

CONTROLLERS: dict[str, ControllerSpec] = {
    spec.name: spec
    for spec in (
        ControllerSpec(
            name="asmc",
            law_factory=Guan2008AdaptiveSlidingLaw.from_mapping,
            preset="asmc_guan2008",
            overrides={},
            description="adaptive sliding mode control, Guan & Pan 2008 (bench-tuned, 1 kHz)",
            law="asmc",
        ),
        ControllerSpec(
            name="asmc-noadapt",
            law_factory=Guan2008AdaptiveSlidingLaw.from_mapping,
            preset="asmc_guan2008",
            overrides={"adaptation": False},
            description="Guan & Pan 2008 sliding mode control without adaptation (all Gamma = 0)",
            law="asmc",
        ),
        ControllerSpec(
            name="asmc-paper",
            law_factory=Guan2008AdaptiveSlidingLaw.from_mapping,
            preset="asmc_guan2008",
            overrides=_PAPER_OVERRIDES,
            description=("Guan & Pan 2008 with the paper's gains (rates rescaled to SI theta), no valve or "
                         "filter-lag compensation"),
            law="asmc",
        ),
        ControllerSpec(
            name="absmc-dz",
            law_factory=Wang2022AbsmcDzLaw.from_mapping,
            preset="absmc_dz_wang2022",
            overrides={},
            description="adaptive backstepping sliding mode + smooth dead-zone inverse, Wang et al. 2022 (bench-tuned)",
            bench="pump_cylinder",
            law="wang2022_absmc_dz",
            actuators=(PUMP_MOTOR,),
        ),
        ControllerSpec(
            name="pid",
            law_factory=PidLaw.from_mapping,
            preset="pid_wang2022",
            overrides={},
            description="PID, filtered derivative, anti-windup (baseline of Wang et al. 2022; bench-tuned)",
            bench="pump_cylinder",
            law="pid",
            actuators=ALL_ACTUATORS,
            tunings={"valve_cylinder": "pid_guan2008", "pneumatic_cylinder": "pid_huang2008"},
        ),
        ControllerSpec(
            name="fat-amssc",
            law_factory=Huang2008FatAmsscLaw.from_mapping,
            preset="fat_amssc_huang2008",
            overrides={},
            description=(
                "FAT-based adaptive multiple-surface sliding control, Huang & Tsai 2008 (bench-tuned, no pressures)"
            ),
            bench="pneumatic_cylinder",
            law="huang2008_fat_amssc",
            actuators=ALL_ACTUATORS,
            tunings={"valve_cylinder": "fat_amssc_guan2008", "pump_cylinder": "fat_amssc_wang2022"},
        ),
        ControllerSpec(
            name="fat-amssc-paper",
            law_factory=Huang2008FatAmsscLaw.from_mapping,
            preset="fat_amssc_huang2008",
            overrides=dict(HUANG2008_PAPER_GAINS),
            description=(
                "Huang & Tsai 2008 FAT-AMSSC with the paper's gains (K = [1000, 100, 2], c = 1, Q = 100 I, sigma = 1)"
            ),
            bench="pneumatic_cylinder",
            law="huang2008_fat_amssc",
            actuators=ALL_ACTUATORS,
            tuning_note="the paper's gains are for its pneumatic rig; fat-amssc has the other benches' tunings",
        ),
        ControllerSpec(
            name="excitation",
            law_factory=ExcitationLaw.from_mapping,
            preset="excitation_guan2008",
            description="plant-only frequency-response test: u0 + weak PD position loop + excitation on the command",
            law="excitation",
            actuators=ALL_ACTUATORS,
            tunings={"pneumatic_cylinder": "excitation_huang2008", "pump_cylinder": "excitation_wang2022"},
        ),
    )
}

#: Registered names that are test instruments, not controllers: ``eh-bench matrix`` does not rank them.
TEST_INSTRUMENTS = frozenset({"excitation"})


def controller_names() -> list[str]:
    return sorted(CONTROLLERS)


def controller_spec(name: str) -> ControllerSpec:
    try:
        return CONTROLLERS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown controller {name!r}; available: {', '.join(controller_names())}") from None


def _load_preset(name: str) -> dict[str, Any]:
    from .presets import PRESETS

    return PRESETS.load(name)


def preset_mapping(name: str, bench: str | None = None) -> dict[str, Any]:
    """The full flat parameter mapping the law of controller ``name`` is built from (no overrides).

    ``bench``: the bench it will drive (None: its home bench); its tuning preset is the base.
    The name's own ``overrides`` belong to its home tuning.
    """
    spec = controller_spec(name)
    preset = spec.preset_for(bench)
    mapping = _load_preset(preset)
    if spec.law and mapping.get("law", spec.law) != spec.law:
        raise ValueError(f"preset {preset!r} is for law {mapping.get('law')!r}, controller {name!r} needs {spec.law!r}")
    if preset == spec.preset:
        mapping.update(spec.overrides)
    return mapping


def _tuning_bench(spec: ControllerSpec, bench: str | None, overrides: Mapping[str, Any]) -> str | None:
    """The bench whose tuning to start from.

    The argument, else a ``bench`` parameter, else the bench whose tuning preset a
    ``preset`` parameter names (a tuning's own parameter file).
    """
    if bench:
        return bench
    if overrides.get("bench"):
        return str(overrides["bench"])
    preset = overrides.get("preset")
    for tuned_bench, tuned_preset in spec.tunings.items():
        if preset == tuned_preset:
            return tuned_bench
    return None


def tuning_preset(name: str, overrides: Mapping[str, Any] | None = None, bench: str | None = None) -> str:
    """The preset :func:`make_law` starts from for these arguments."""
    spec = controller_spec(name)
    return spec.preset_for(_tuning_bench(spec, bench, overrides or {}))


def make_law(name: str, overrides: Mapping[str, Any] | None = None, bench: str | None = None) -> ControlLaw:
    """Build the law of controller ``name`` for ``bench`` (None: see :func:`_tuning_bench`).

    From that bench's tuning preset, then the name's overrides (home bench), then ``overrides``.
    """
    spec = controller_spec(name)
    if overrides is not None and not isinstance(overrides, Mapping):
        raise ValueError(f"overrides must be a mapping, got {type(overrides).__name__}")
    mapping = preset_mapping(name, _tuning_bench(spec, bench, overrides or {}))
    if overrides:
        law = overrides.get("law")
        if law not in (None, "", spec.law):
            raise ValueError(f"law {law!r} does not match controller {name!r} (law {spec.law!r})")
        mapping.update({k: v for k, v in overrides.items() if k not in RESERVED_KEYS})
    # A preset's reference.* is the trajectory for the controller node, not the law's.
    params = {k: v for k, v in mapping.items() if k not in RESERVED_KEYS and not k.startswith("reference.")}
    return spec.law_factory(params)
