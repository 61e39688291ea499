"""``eh-bench identify``: fit a bench plant's uncertain parameters to a recorded run (docs/identify.md).

The recorded command sequence (``bench/command``, the command answering each tick) is
replayed through the bench's plant model in-process, tick for tick as the bench runs
it (the state sampled at t_k, the command held over the tick), and chosen parameters
are fitted to the recorded measurements (``bench/state``) by bounded nonlinear least
squares (``scipy.optimize.least_squares``, trust-region reflective):

* **the residual**, per fitted signal and tick: simulated reading minus recorded
  reading, over the signal's standard deviation on the fitted part and the square root
  of its sample count, so that the cost is half the sum over signals of NRMSE^2 and
  each signal weighs the same whatever its unit;
* **the sensors are modelled** in the replay: the plant's own instrument chain with
  its deterministic parts (the transducers' analog lag, the DAQ's difference velocity
  or its tracking observer), with **noise off and quantisation off**. The recorded
  noise is a draw no model reproduces (on a real rig it has no seed; matching the
  bench's seed would reproduce it only for a bag this bench made, a fit that proves
  nothing), and a quantised simulated reading is piecewise constant in the
  parameters, which leaves the least-squares Jacobian zero or infinite. Both stay in
  the residual as measurement error, which is what they are;
* **parameters** are fitted as log-factors on their initial value: from the bench's
  preset, or from the scenario the bag names (its preset and its stated
  ``plant_overrides``: the run's conditions), never from the bag's own plant
  parameters; bounds from the bench's uncertainty spread
  (``eh_bench/studies/uncertainty/<bench>.yaml``: the group's factor range), for a
  parameter the spread does not name ×[0.5, 2], within the parameter's declared range.
  ``static_friction_n`` follows ``coulomb_friction_n`` (their ratio kept) when only the
  latter is fitted, as the spread moves them;
* **the split**: the first ``fit_fraction`` of the bag is fitted, the rest is held out
  and only predicted (the replay runs through the whole bag, so the held-out part
  starts from the state the fitted model reached);
* **several starts** (``starts``): the first at the initial values, the others drawn
  uniformly in log-factor within the bounds (seeded); the lowest cost wins;
* **confidence**: the covariance at the optimum, A^-1 B A^-1 with A = J^T J (J the
  finite-difference Jacobian in log-factor) and B = sum over the signals of
  v_s tau_s J_s^T J_s (v_s the signal's residual mean square, tau_s its integrated
  autocorrelation time in samples: neighbouring residuals of filtered noise and model
  error are not independent, and counting them as such would shrink the intervals; a
  signal that is all noise does not widen the others'); 95 % intervals
  exp(theta +- 1.96 sd) times the initial value; the correlation matrix; a parameter is **not identified** when its relative
  interval is wider than ±50 %, when it is correlated with another beyond 0.95, or when
  it ends on a bound;
* **quality**: NRMSE = rms(simulated - recorded) / std(recorded) per signal, on the
  fitted and on the held-out part, for the initial values and for the fit.

A fit **fails** when the solver stops without converging (status <= 0), when its
result is not finite, or when it does not lower the cost of the initial values; a
failed fit writes no preset. Bags without a state or a command, shorter than
``MIN_TICKS``, or whose command is a hold (its spread below ``MIN_COMMAND_SPREAD`` of
the command's range) are refused before anything is fitted.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypedDict

import numpy as np
from scipy import optimize

from eh_plant_sim.registry import PLANTS, plant_spec

from ..bag.bagio import BenchRecording, read_bench_bag
from ..bag.metrics import jsonable
from ..bench.plant_files import PRESET_NAME, write_plant_file
from ..bench.scenarios import ScenarioError, load_scenario
from ..reports.document import Cell, Document, write_text_atomic
from .uncertainty import UncertaintyError, load_uncertainty

#: the preset each bench's identification starts from when neither a scenario nor --preset names one
DEFAULT_PRESETS = {"valve_cylinder": "guan2008_nominal", "pneumatic_cylinder": "huang2008_rig",
                   "pump_cylinder": "wang2022_rig"}
#: parameters fitted when --params is not given
DEFAULT_PARAMETERS = {
    "valve_cylinder": ("bulk_modulus_pa", "coulomb_friction_n", "viscous_friction_n_s_m", "valve_bandwidth_hz"),
    "pneumatic_cylinder": ("valve_nominal_flow_l_min", "coulomb_friction_n", "viscous_friction_n_s_m"),
    "pump_cylinder": ("bulk_modulus_pa", "pump_internal_leakage_m3_s_pa", "load_force_n", "coulomb_friction_n"),
}
#: the recorded signals fitted when --signals is not given
DEFAULT_SIGNALS = {
    "valve_cylinder": ("x_m", "v_m_s", "p1_pa", "p2_pa"),
    "pneumatic_cylinder": ("x_m", "v_m_s", "p1_pa", "p2_pa"),
    "pump_cylinder": ("x_m", "pa_pa", "pb_pa", "motor_speed_rad_s"),
}
#: the replay's instruments: noise off, quantisation off (the module docstring says why)
REPLAY_INSTRUMENTS = {
    "valve_cylinder": {"adc_bits": 0, "position_noise_std_m": 0.0, "velocity_noise_std_m_s": 0.0,
                       "acceleration_noise_std_m_s2": 0.0, "pressure_noise_std_pa": 0.0},
    "pneumatic_cylinder": {"position_resolution_m": 0.0, "pressure_adc_bits": 0, "pressure_noise_std_pa": 0.0},
    "pump_cylinder": {"position_resolution_m": 0.0, "position_noise_std_m": 0.0, "pressure_adc_bits": 0,
                      "pressure_noise_std_pa": 0.0, "motor_speed_noise_std_rad_s": 0.0,
                      "entry_thickness_force_std_n": 0.0},
}
#: ratios kept when only the first parameter is fitted
TIED = {"coulomb_friction_n": ("static_friction_n",)}
DEFAULT_FACTOR = (0.5, 2.0)
MIN_TICKS = 2000
MIN_COMMAND_SPREAD = 1e-3
FIT_FRACTION = 0.7
REL_CI_LIMIT = 0.5
CORRELATION_LIMIT = 0.95
#: finite-difference step of the Jacobian, in log-factor (a 0.1 % change of the parameter)
DIFF_STEP = 1e-3
#: least_squares stops when an iteration changes the cost or the log-factors by less than this, relatively
FTOL = 1e-6
Z95 = 1.959964


class IdentifyError(ValueError):
    """The bag cannot be identified from (missing topics, too short, no excitation) or the request is invalid."""


@dataclass
class Replay:
    """A recording's command sequence and measurements, ready to replay through a plant model."""

    bench: str
    base: dict                  # the plant mapping the fit starts from (without the replay's instrument settings)
    base_source: str
    command: np.ndarray         # u_k, k = 0..n-1
    measured: np.ndarray        # (n, len(signals))
    signals: tuple[str, ...]
    ticks: np.ndarray
    t_s: np.ndarray
    split: int                  # rows [0, split) are fitted, [split, n) held out
    notes: list[str] = field(default_factory=list)

    def simulate(self, values: Mapping[str, float]) -> np.ndarray:
        """The readings of the model with ``values`` over the replay (noise and quantisation off)."""
        mapping = {**self.base, **values, **REPLAY_INSTRUMENTS[self.bench]}
        model = plant_spec(self.bench).build(mapping)
        names = list(model.signal_names)
        cols = [names.index(s) for s in self.signals]
        rows: list = []
        keep, measure, step = rows.append, model.measure_values, model.step
        for u in self.command.tolist():
            keep(measure())
            step(u, 1e-3)
        return np.array(rows)[:, cols]


def _spread_bounds(bench: str, base: Mapping[str, Any]) -> dict[str, tuple[float, float, str]]:
    """parameter -> (low, high, why) from the bench's uncertainty spread."""
    try:
        spread = load_uncertainty(bench)
    except UncertaintyError:
        return {}
    out = {}
    for group in spread.groups:
        for p in group.parameters:
            if p in base and isinstance(base[p], (int, float)) and not isinstance(base[p], bool):
                a, b = float(base[p]) * group.low, float(base[p]) * group.high
                out[p] = (min(a, b), max(a, b), f"spread group {group.name} ×[{group.low:g}, {group.high:g}]")
    return out


def _declared_range(bench: str, name: str) -> tuple[float, float]:
    import dataclasses

    spec = plant_spec(bench)
    params_class = type(spec.build({}).params)
    meta = {f.name: f.metadata for f in dataclasses.fields(params_class)}[name]
    lo = -math.inf if meta.get("lo") is None else float(meta["lo"])
    hi = math.inf if meta.get("hi") is None else float(meta["hi"])
    if meta.get("lo_open"):
        lo = math.nextafter(lo, math.inf)
    return lo, hi


def prepare(rec: BenchRecording, bench: str, *, preset: str | None = None, signals: Sequence[str] | None = None,
            fit_fraction: float = FIT_FRACTION, overrides: Mapping[str, Any] | None = None,
            duration_s: float | None = None) -> Replay:
    """Check ``rec`` and lay it out for the replay (refusing what cannot be identified, with the reason)."""
    if bench not in PLANTS:
        raise IdentifyError(f"unknown bench {bench!r}; available: {', '.join(sorted(PLANTS))}")
    recorded = rec.plant_info.get("bench")
    notes = []
    if recorded and recorded != bench:
        raise IdentifyError(f"{rec.path}: recorded on bench {recorded!r}, --bench is {bench!r}")
    state, command = rec.state, rec.command
    if state is None or len(state) == 0:
        raise IdentifyError(f"{rec.path}: no bench/state messages: the fit needs the recorded measurements")
    if command is None or len(command) == 0 or not command.names:
        raise IdentifyError(f"{rec.path}: no bench/command messages: the fit replays the recorded commands")
    model_signals = plant_spec(bench).signal_names
    wanted = tuple(signals or DEFAULT_SIGNALS[bench])
    missing = [s for s in wanted if s not in state.names]
    if missing:
        raise IdentifyError(f"{rec.path}: bench/state has no {', '.join(missing)} (it has {', '.join(state.names)})")
    unknown = [s for s in wanted if s not in model_signals]
    if unknown:
        raise IdentifyError(f"{bench} does not measure {', '.join(unknown)}; it measures {', '.join(model_signals)}")
    s_ticks, s_idx = np.unique(state.ticks, return_index=True)
    c_ticks, c_idx = np.unique(command.ticks, return_index=True)
    first = int(max(s_ticks[0], c_ticks[0]))
    last = int(min(s_ticks[-1], c_ticks[-1]))
    if duration_s is not None:
        last = min(last, first + int(round(duration_s / 1e-3)) - 1)
    ticks = np.arange(first, last + 1, dtype=np.int64)
    if ticks.size < MIN_TICKS:
        raise IdentifyError(f"{rec.path}: {max(0, ticks.size)} ticks with both a state and a command; at least "
                            f"{MIN_TICKS} ({MIN_TICKS * 1e-3:g} s) are needed to fit and to hold a part out")
    if first != 0:
        notes.append(f"the bag starts at tick {first}: the replay starts there from the initial state")
    at = np.searchsorted(c_ticks, ticks)
    hit = (at < c_ticks.size) & (c_ticks[np.minimum(at, c_ticks.size - 1)] == ticks)
    u_all = command.values[c_idx, 0]
    u = np.empty(ticks.size)
    u[hit] = u_all[at[hit]]
    if not hit.all():
        # the plant holds the newest command it has (real time; lockstep never lacks one)
        last_u = float(u_all[0])
        for i in range(ticks.size):
            if hit[i]:
                last_u = u[i]
            else:
                u[i] = last_u
        notes.append(f"{int((~hit).sum())} ticks without a command: the previous command was held")
    at = np.searchsorted(s_ticks, ticks)
    hit = (at < s_ticks.size) & (s_ticks[np.minimum(at, s_ticks.size - 1)] == ticks)
    rows = s_idx[np.minimum(at, s_ticks.size - 1)]
    y = np.column_stack([state.column(s)[rows] for s in wanted])
    if not hit.all():
        y[~hit] = np.nan
        notes.append(f"{int((~hit).sum())} ticks without a state: left out of the residual")
    if not np.isfinite(u).all():
        raise IdentifyError(f"{rec.path}: non-finite commands; the replay cannot hold them")
    spec = plant_spec(bench)
    lo, hi = spec.model.command_limits
    split = int(round(fit_fraction * ticks.size))
    if not 0.2 <= fit_fraction <= 1.0:
        raise IdentifyError(f"fit_fraction must be in [0.2, 1], got {fit_fraction}")
    spread = float(np.std(u[:split]))
    if spread < MIN_COMMAND_SPREAD * (hi - lo):
        raise IdentifyError(f"{rec.path}: the command is a hold (std {spread:.3g} over the fitted part, below "
                            f"{MIN_COMMAND_SPREAD:g} of the command's range {lo:g}..{hi:g}): there is no excitation "
                            f"to identify from")
    # where the fit starts: the scenario the bag names (preset + its stated conditions), else a preset
    base, source = None, ""
    scenario_name = rec.run_info.get("scenario")
    if preset is None and isinstance(scenario_name, str):
        try:
            scenario = load_scenario(scenario_name)
        except ScenarioError:
            scenario = None
        if scenario is not None and scenario.bench == bench:
            from ..bench.parameter_files import plant_model_parameters

            base = plant_model_parameters(scenario, scenario.seed)
            source = f"scenario {scenario.name} (preset {scenario.plant_preset} and its plant_overrides)"
    if base is None:
        from eh_plant_sim.presets import PRESETS

        name = preset or (rec.plant_info.get("preset") if rec.plant_info.get("preset") else None)
        try:
            mapping = PRESETS.load(name) if name else None
        except ValueError:
            mapping = None
        if mapping is None or mapping.get("bench", bench) != bench:
            if preset is not None:
                raise IdentifyError(f"preset {preset!r} is not a preset of {bench}")
            name = DEFAULT_PRESETS[bench]
            mapping = PRESETS.load(name)
        base = {k: v for k, v in mapping.items() if k not in ("preset", "bench")}
        source = f"preset {name}"
        x0 = float(y[0, wanted.index("x_m")]) if "x_m" in wanted and np.isfinite(y[0, wanted.index("x_m")]) else None
        if x0 is not None and "initial_position_m" in base:
            base["initial_position_m"] = x0
            notes.append(f"initial position from the first recorded position, {x0:.6g} m")
    base.update(overrides or {})
    try:
        spec.build(base)
    except ValueError as exc:
        raise IdentifyError(f"the initial plant parameters do not build: {exc}") from None
    return Replay(bench, base, source, u, y, wanted, ticks, ticks * 1e-3, split, notes)


@dataclass
class Parameter:
    name: str
    initial: float
    low: float
    high: float
    why: str
    tied: tuple[str, ...] = ()
    log: bool = True

    def value(self, theta: float) -> float:
        return self.initial * math.exp(theta) if self.log else theta

    def theta_bounds(self) -> tuple[float, float]:
        if self.log:
            return math.log(self.low / self.initial), math.log(self.high / self.initial)
        return self.low, self.high


def parameters_to_fit(replay: Replay, names: Sequence[str],
                      bounds: Mapping[str, tuple[float, float]] | None = None) -> list[Parameter]:
    base = replay.base
    spread = _spread_bounds(replay.bench, base)
    out = []
    if not names:
        raise IdentifyError("no parameter to fit")
    if len(set(names)) != len(names):
        raise IdentifyError(f"a parameter is named twice in {list(names)}")
    for name in names:
        if name not in base:
            from eh_msgs_util.params import unknown_name_error

            raise IdentifyError(unknown_name_error(name, sorted(base)))
        value = base[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise IdentifyError(f"parameter {name} is not a number ({value!r}): it cannot be fitted")
        value = float(value)
        lo_decl, hi_decl = _declared_range(replay.bench, name)
        if bounds and name in bounds:
            lo, hi = (float(bounds[name][0]), float(bounds[name][1]))
            why = "given"
        elif name in spread:
            lo, hi, why = spread[name]
        else:
            lo, hi = sorted((value * DEFAULT_FACTOR[0], value * DEFAULT_FACTOR[1]))
            why = f"not in the spread: ×[{DEFAULT_FACTOR[0]:g}, {DEFAULT_FACTOR[1]:g}]"
        lo, hi = max(lo, lo_decl), min(hi, hi_decl)
        log = value != 0.0 and lo * value > 0 and hi * value > 0
        if value == 0.0 and not (bounds and name in bounds):
            raise IdentifyError(f"parameter {name} starts at 0: give its range with --bound {name}=LOW:HIGH")
        if not lo < hi or not lo <= value <= hi:
            raise IdentifyError(f"parameter {name}: its initial value {value:g} is not inside its bounds "
                                f"[{lo:g}, {hi:g}]")
        tied = tuple(t for t in TIED.get(name, ()) if t not in names and t in base)
        if log and value < 0:
            lo, hi = hi, lo  # a negative value: the factor's range is reversed
        out.append(Parameter(name, value, lo, hi, why, tied, log))
    return out


@dataclass
class FitResult:
    bench: str
    parameters: list[dict]
    correlation: list[list[float]]
    not_identified: list[dict]
    nrmse: dict
    cost_initial: float
    cost: float
    success: bool
    message: str
    status: int
    iterations: int
    evaluations: int
    starts: list[dict]
    wall_s: float
    values: dict
    replay: Replay = field(repr=False)
    simulated_initial: np.ndarray = field(repr=False)
    simulated_fit: np.ndarray = field(repr=False)
    autocorrelation_ticks: float = 1.0

    def summary(self) -> dict:
        return {
            "bench": self.bench, "success": self.success, "message": self.message, "status": self.status,
            "cost_initial": self.cost_initial, "cost": self.cost, "iterations": self.iterations,
            "evaluations": self.evaluations, "wall_s": self.wall_s, "starts": self.starts,
            "parameters": self.parameters, "parameter_names": [p["name"] for p in self.parameters],
            "correlation": self.correlation, "not_identified": self.not_identified, "nrmse": self.nrmse,
            "signals": list(self.replay.signals), "fitted_ticks": [int(self.replay.ticks[0]),
                                                                   int(self.replay.ticks[self.replay.split - 1])],
            "held_out_ticks": ([int(self.replay.ticks[self.replay.split]), int(self.replay.ticks[-1])]
                               if self.replay.split < self.replay.ticks.size else None),
            "initial_values_from": self.replay.base_source, "notes": self.replay.notes,
            "residual_autocorrelation_ticks": self.autocorrelation_ticks,
        }


def _nrmse(sim: np.ndarray, meas: np.ndarray, scale: np.ndarray | None = None) -> list[float | None]:
    out: list[float | None] = []
    for j in range(meas.shape[1]):
        ok = np.isfinite(meas[:, j]) & np.isfinite(sim[:, j])
        if ok.sum() < 2:
            out.append(None)
            continue
        sd = float(np.nanstd(meas[ok, j])) if scale is None else float(scale[j])
        rms = float(np.sqrt(np.mean((sim[ok, j] - meas[ok, j]) ** 2)))
        out.append(rms / sd if sd > 0 else None)
    return out


def _autocorrelation_time(r: np.ndarray, max_lag: int = 500) -> float:
    """Integrated autocorrelation time (in samples) of one residual series, summed up to its first zero."""
    r = r[np.isfinite(r)]
    if r.size < 4 or not np.any(r):
        return 1.0
    r = r - r.mean()
    n = r.size
    f = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:min(max_lag, n)]
    acf = acf / acf[0]
    below = np.flatnonzero(acf <= 0)
    end = int(below[0]) if below.size else acf.size
    return float(max(1.0, 1.0 + 2.0 * acf[1:end].sum()))


_WORKER_REPLAY: Replay | None = None


def _worker_init(replay: Replay) -> None:
    global _WORKER_REPLAY
    _WORKER_REPLAY = replay


def _worker_simulate(values: dict) -> np.ndarray | None:
    replay = _WORKER_REPLAY
    if replay is None:
        raise RuntimeError("_worker_simulate runs only in a worker started with _worker_init")
    try:
        return replay.simulate(values)[:replay.split]
    except (ValueError, ArithmeticError):
        return None


def identify(replay: Replay, names: Sequence[str], *, bounds: Mapping[str, tuple[float, float]] | None = None,
             starts: int = 1, seed: int = 0, max_evaluations: int = 60, jobs: int = 1,
             progress: Callable[[str], None] = print) -> FitResult:
    """Fit ``names`` to the replay (module docstring).

    ``jobs`` > 1: the Jacobian's columns are replayed in that many worker processes (forked,
    so each has the compiled plant already); the figures do not depend on it.
    """
    pool = None
    if jobs > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork"),
                                   initializer=_worker_init, initargs=(replay,))
    try:
        return _identify(replay, names, bounds, starts, seed, max_evaluations, pool, progress)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)


class _Progress(TypedDict):
    evaluations: int
    iterations: int
    best: float


def _identify(replay: Replay, names: Sequence[str], bounds, starts: int, seed: int, max_evaluations: int, pool,
              progress: Callable[[str], None]) -> FitResult:
    params = parameters_to_fit(replay, names, bounds)
    n_fit = replay.split
    meas = replay.measured
    fitted = meas[:n_fit]
    scale = np.array([np.nanstd(fitted[:, j]) for j in range(meas.shape[1])])
    if np.any(~(scale > 0)):
        flat = [s for s, v in zip(replay.signals, scale) if not v > 0]
        raise IdentifyError(f"signal(s) {', '.join(flat)} do not vary over the fitted part: leave them out "
                            f"(--signals)")
    counts = np.isfinite(fitted).sum(axis=0)
    weights = 1.0 / (scale * np.sqrt(counts))
    valid = np.isfinite(fitted)
    lo_b = np.array([p.theta_bounds()[0] for p in params])
    hi_b = np.array([p.theta_bounds()[1] for p in params])
    started = time.monotonic()
    state: _Progress = {"evaluations": 0, "iterations": 0, "best": math.inf}

    def values_of(theta: np.ndarray) -> dict[str, float]:
        out = {}
        for p, th in zip(params, theta):
            v = p.value(float(th))
            out[p.name] = v
            for t in p.tied:
                out[t] = float(replay.base[t]) * (v / p.initial)
        return out

    def to_residual(sim: np.ndarray | None) -> np.ndarray:
        if sim is None:
            return np.full(int(valid.sum()), 1e3)
        r = ((sim[:n_fit] - fitted) * weights)[valid]
        if not np.isfinite(r).all():
            return np.full(r.size, 1e3)
        return r

    def residual(theta: np.ndarray) -> np.ndarray:
        state["evaluations"] += 1
        try:
            return to_residual(replay.simulate(values_of(theta)))
        except (ValueError, ArithmeticError):
            return to_residual(None)

    def jacobian(theta: np.ndarray, r0: np.ndarray | None = None) -> np.ndarray:
        r0 = residual(theta) if r0 is None else r0
        points, steps = [], []
        for i in range(theta.size):
            t = theta.copy()
            h = DIFF_STEP if t[i] + DIFF_STEP <= hi_b[i] else -DIFF_STEP
            t[i] += h
            points.append(t)
            steps.append(h)
        if pool is not None:
            state["evaluations"] += len(points)
            sims = list(pool.map(_worker_simulate, [values_of(t) for t in points]))
            cols = [(to_residual(sim) - r0) / h for sim, h in zip(sims, steps)]
        else:
            cols = [(residual(t) - r0) / h for t, h in zip(points, steps)]
        state["iterations"] += 1
        cost = 0.5 * float(r0 @ r0)
        state["best"] = min(state["best"], cost)
        shown = ", ".join(f"{p.name} {p.value(float(th)):.4g}" for p, th in zip(params, theta))
        progress(f"  iteration {state['iterations']:>3}: cost {cost:.6g}  ({shown})  "
                 f"{time.monotonic() - started:.1f} s, {state['evaluations']} replays")
        return np.column_stack(cols)

    theta0 = np.zeros(len(params))
    for i, p in enumerate(params):
        if not p.log:
            theta0[i] = p.initial
    r_initial = residual(theta0)
    cost_initial = 0.5 * float(r_initial @ r_initial)
    progress(f"identify: {len(params)} parameters on {replay.signals} over {n_fit} ticks "
             f"({replay.ticks.size - n_fit} held out); initial cost {cost_initial:.6g}")
    rng = np.random.default_rng(seed)
    runs = []
    for k in range(max(1, starts)):
        start = theta0 if k == 0 else rng.uniform(lo_b, hi_b)
        progress(f" start {k + 1} of {max(1, starts)}: " + ", ".join(
            f"{p.name} {p.value(float(th)):.4g}" for p, th in zip(params, start)))
        cache: dict[bytes, np.ndarray] = {}

        def fun(theta, cache=cache):
            r = residual(theta)
            cache.clear()
            cache[theta.tobytes()] = r
            return r

        def jac(theta, cache=cache):
            return jacobian(theta, cache.get(theta.tobytes()))

        sol = optimize.least_squares(fun, np.clip(start, lo_b, hi_b), jac=jac, bounds=(lo_b, hi_b), method="trf",
                                     x_scale=1.0, ftol=FTOL, xtol=FTOL, gtol=1e-10, max_nfev=max_evaluations)
        runs.append(sol)
        progress(f" start {k + 1}: cost {sol.cost:.6g}, {sol.message}")
    best = min(runs, key=lambda s: s.cost if np.isfinite(s.cost) else math.inf)
    theta = best.x
    r = residual(theta)
    J = jacobian(theta, r)
    values = values_of(theta)
    sim_fit = replay.simulate(values)
    sim_initial = replay.simulate(values_of(theta0))
    # covariance in log-factor: the sandwich A^-1 B A^-1 with A = J^T J and B = sum over signals of
    # v_s tau_s J_s^T J_s (v_s the signal's residual mean square, tau_s its autocorrelation time), so that
    # a noisy signal does not widen the others' intervals and correlated residuals count as fewer samples
    resid = (sim_fit[:n_fit] - fitted) * weights
    rows_signal = np.broadcast_to(np.arange(meas.shape[1]), fitted.shape)[valid]
    taus = [_autocorrelation_time(resid[:, j]) for j in range(resid.shape[1])]
    tau = float(np.average(taus, weights=counts))
    jtj = J.T @ J
    middle = np.zeros_like(jtj)
    for j in range(meas.shape[1]):
        Js = J[rows_signal == j]
        rs = r[rows_signal == j]
        if rs.size:
            middle += float(rs @ rs) / rs.size * taus[j] * (Js.T @ Js)
    try:
        inv = np.linalg.inv(jtj)
        cov = inv @ middle @ inv
    except np.linalg.LinAlgError:
        cov = np.full((len(params), len(params)), np.inf)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    out_params, not_identified = [], []
    for i, p in enumerate(params):
        v = values[p.name]
        if p.log:
            ci = (v * math.exp(-Z95 * sd[i]), v * math.exp(Z95 * sd[i])) if math.isfinite(sd[i]) else (None, None)
            rel = math.exp(Z95 * sd[i]) - 1.0 if math.isfinite(sd[i]) else math.inf
        else:
            ci = (v - Z95 * sd[i], v + Z95 * sd[i])
            rel = Z95 * sd[i] / abs(v) if v else math.inf
        if ci[0] is not None and ci[0] > ci[1]:
            ci = (ci[1], ci[0])
        at_bound = bool(np.isclose(theta[i], lo_b[i], atol=1e-6) or np.isclose(theta[i], hi_b[i], atol=1e-6))
        reasons = []
        if not math.isfinite(rel) or rel > REL_CI_LIMIT:
            reasons.append(f"its 95 % interval is wider than ±{100 * REL_CI_LIMIT:.0f} %")
        for j, q in enumerate(params):
            if j != i and np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_LIMIT:
                reasons.append(f"correlated with {q.name} ({corr[i, j]:+.3f})")
        if at_bound:
            reasons.append("it ends on a bound of its range")
        entry = {"name": p.name, "initial": p.initial, "estimate": v, "ci95": list(ci), "rel_ci95": rel,
                 "bounds": [min(p.low, p.high), max(p.low, p.high)], "bounds_from": p.why, "tied": list(p.tied),
                 "change_pct": 100.0 * (v / p.initial - 1.0) if p.initial else None, "identified": not reasons,
                 "why_not": reasons}
        out_params.append(entry)
        if reasons:
            not_identified.append({"name": p.name, "why": reasons})
    parts = {"fitted": slice(0, n_fit), "held_out": slice(n_fit, replay.ticks.size)}
    nrmse: dict[str, dict] = {}
    for label, sim in (("initial", sim_initial), ("fit", sim_fit)):
        nrmse[label] = {}
        for part, sl in parts.items():
            if sl.start >= sl.stop:
                continue
            nrmse[label][part] = dict(zip(replay.signals, _nrmse(sim[sl], meas[sl], scale)))
    cost = 0.5 * float(r @ r)
    finite = np.isfinite(cost) and np.all(np.isfinite(theta))
    success = bool(best.status > 0 and finite and cost <= cost_initial * (1 + 1e-12))
    message = best.message
    if not finite:
        message = "the fit is not finite"
    elif cost > cost_initial * (1 + 1e-12):
        message = f"the fit's cost {cost:.6g} is above the initial values' {cost_initial:.6g}"
    elif best.status <= 0:
        message = f"the solver did not converge: {best.message}"
    return FitResult(
        bench=replay.bench, parameters=out_params, correlation=corr.tolist(), not_identified=not_identified,
        nrmse=nrmse, cost_initial=cost_initial, cost=cost, success=success, message=message,
        status=int(best.status), iterations=state["iterations"], evaluations=state["evaluations"],
        starts=[{"cost": float(s.cost), "status": int(s.status), "nfev": int(s.nfev),
                 "estimate": dict(zip([p.name for p in params], [p.value(float(t)) for p, t in zip(params, s.x)]))}
                for s in runs],
        wall_s=time.monotonic() - started, values=values, replay=replay, simulated_initial=sim_initial,
        simulated_fit=sim_fit, autocorrelation_ticks=tau,
    )


# --------------------------------------------------------------------------- outputs


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def format_result(result: FitResult) -> str:
    lines = [f"{'parameter':<34} {'initial':>11} {'estimate':>11} {'95 % interval':>25} {'change':>8}  identified"]
    for p in result.parameters:
        ci = p["ci95"]
        ci_text = f"{_fmt(ci[0])} .. {_fmt(ci[1])}" if ci[0] is not None else "-"
        lines.append(f"{p['name']:<34} {_fmt(p['initial']):>11} {_fmt(p['estimate']):>11} {ci_text:>25} "
                     f"{(_fmt(p['change_pct']) + ' %') if p['change_pct'] is not None else '-':>8}  "
                     + ("yes" if p["identified"] else "NO: " + "; ".join(p["why_not"])))
    names = [p["name"] for p in result.parameters]
    if len(names) > 1:
        lines.append("correlation: " + "; ".join(
            f"{names[i]}/{names[j]} {result.correlation[i][j]:+.2f}" for i in range(len(names))
            for j in range(i + 1, len(names))))
    for part in ("fitted", "held_out"):
        fit = result.nrmse["fit"].get(part)
        ini = result.nrmse["initial"].get(part)
        if fit:
            lines.append(f"NRMSE {part.replace('_', '-'):<9} " + ", ".join(
                f"{s} {_fmt(fit[s])} (initial {_fmt(ini[s])})" for s in fit))
    lines.append(f"cost {result.cost_initial:.6g} -> {result.cost:.6g} in {result.iterations} iterations, "
                 f"{result.evaluations} replays, {result.wall_s:.1f} s; {'success' if result.success else 'FAILED'}: "
                 f"{result.message}")
    return "\n".join(lines)


def _plots(result: FitResult, out: Path) -> list[Path]:
    from ..reports.plots import DPI, _figure, axis_label, envelope

    rp = result.replay
    rows = len(rp.signals)
    fig, axes = _figure(rows, 1, height=1.9 * rows + 1.2)
    t = rp.t_s
    split_t = t[rp.split] if rp.split < t.size else None
    for i, name in enumerate(rp.signals):
        ax = axes[i, 0]
        scale = 1e3 if name.endswith("_m") or name.endswith("_m_s") else (1e-5 if name.endswith("_pa") else 1.0)
        unit = {"_m": "mm", "_m_s": "mm/s", "_pa": "bar"}
        label = axis_label(name, next((u for s, u in unit.items() if name.endswith(s)), None))
        ax.plot(*envelope(t, rp.measured[:, i] * scale), color="k", lw=0.8, label="recorded")
        ax.plot(*envelope(t, result.simulated_initial[:, i] * scale), color="tab:gray", lw=0.8, ls="--",
                label="replay, initial values")
        ax.plot(*envelope(t, result.simulated_fit[:, i] * scale), color="tab:red", lw=0.9, label="replay, fitted")
        if split_t is not None:
            ax.axvspan(split_t, t[-1], color="tab:blue", alpha=0.07, lw=0)
        ax.set_ylabel(label, fontsize="small")
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize="x-small")
    axes[0, 0].legend(fontsize="x-small", loc="upper right", ncols=3)
    axes[-1, 0].set_xlabel("time [s] (held-out part shaded)")
    fig.suptitle("identify: the recorded run and its replays", x=0.07, ha="left", fontsize="medium")
    out.mkdir(parents=True, exist_ok=True)
    path = out / "overlay.png"
    fig.savefig(path, dpi=DPI)
    paths = [path]
    if split_t is not None:  # the held-out part alone, where the prediction is tested
        fig, axes = _figure(rows, 1, height=1.9 * rows + 1.2)
        sel = slice(rp.split, t.size)
        for i, name in enumerate(rp.signals):
            ax = axes[i, 0]
            ax.plot(t[sel], rp.measured[sel, i], color="k", lw=0.8, label="recorded")
            ax.plot(t[sel], result.simulated_fit[sel, i], color="tab:red", lw=0.9, label="replay, fitted")
            ax.set_ylabel(axis_label(name), fontsize="small")
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize="x-small")
        axes[0, 0].legend(fontsize="x-small", loc="upper right")
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle("identify: the held-out part, predicted", x=0.07, ha="left", fontsize="medium")
        path = out / "held_out.png"
        fig.savefig(path, dpi=DPI)
        paths.append(path)
    return paths


def _bag_name(bag: str) -> str:
    """The bag's name as a reader knows it: ``run/bag`` for a run directory's bag."""
    path = Path(bag)
    return f"{path.parent.name}/{path.name}" if path.name == "bag" and path.parent.name else path.name


def write_outputs(result: FitResult, out: Path, bag: str, name: str | None = None) -> dict:
    """identify.json, identify.md/html, plots; the preset YAML only for a successful fit. Returns the summary."""
    out.mkdir(parents=True, exist_ok=True)
    summary = result.summary()
    summary["bag"] = bag
    plots = _plots(result, out / "plots")
    preset_path = None
    if result.success:
        preset = name or f"{result.replay.bench}_identified"
        if not PRESET_NAME.match(preset):
            raise IdentifyError(f"invalid preset name {preset!r}")
        comments = {p["name"]: (f"identified: {p['estimate']:.6g}, 95 % {_fmt(p['ci95'][0])} .. {_fmt(p['ci95'][1])}"
                                + ("" if p["identified"] else " (NOT identified)")) for p in result.parameters}
        for p in result.parameters:
            for t in p["tied"]:
                comments[t] = f"follows {p['name']} (ratio kept)"
        header = [f"{preset}: plant parameters identified by `eh-bench identify` from {_bag_name(bag)}",
                  f"(bench {result.bench}, docs/identify.md); fitted to {', '.join(result.replay.signals)}.",
                  f"Initial values from {result.replay.base_source};",
                  "the parameters not fitted are those initial values."]
        values = {**result.replay.base, **result.values}
        preset_path = write_plant_file(out / f"{preset}.yaml", preset, result.bench, values, comments, header)
        summary["preset"] = str(preset_path)
    else:
        summary["preset"] = None
    summary["plots"] = [str(p.relative_to(out)) for p in plots]
    write_text_atomic(out / "identify.json", json.dumps(jsonable(summary), indent=1, allow_nan=False) + "\n")
    doc = Document(f"Identification of {result.bench} from {_bag_name(bag)}")
    doc.para(f"{'Success' if result.success else 'FAILED'}: {result.message}. Cost {result.cost_initial:.6g} → "
             f"{result.cost:.6g} in {result.iterations} iterations ({result.evaluations} replays, "
             f"{result.wall_s:.1f} s). Initial values from {result.replay.base_source}; the replay's instruments "
             f"without noise and quantisation (docs/identify.md).")
    doc.table(["parameter", "initial", "estimate", "95 % interval", "change", "bounds", "identified"], [
        [p["name"], Cell(_fmt(p["initial"]), "num"), Cell(_fmt(p["estimate"]), "num"),
         Cell(f"{_fmt(p['ci95'][0])} .. {_fmt(p['ci95'][1])}", "num"),
         Cell(f"{_fmt(p['change_pct'])} %", "num"), f"{_fmt(p['bounds'][0])} .. {_fmt(p['bounds'][1])} ({p['bounds_from']})",
         Cell("yes", "pass") if p["identified"] else Cell("no: " + "; ".join(p["why_not"]), "fail")]
        for p in result.parameters])
    names = [p["name"] for p in result.parameters]
    doc.heading("Correlation of the estimates")
    doc.table(["", *names], [[n, *(Cell(f"{result.correlation[i][j]:+.3f}", "num") for j in range(len(names)))]
                             for i, n in enumerate(names)])
    doc.heading("Fit quality (NRMSE = rms error / std of the recorded signal)")
    rows = []
    for part in ("fitted", "held_out"):
        for label in ("initial", "fit"):
            values = result.nrmse[label].get(part)
            if values:
                rows.append([f"{part.replace('_', '-')} part, {label}", *(Cell(_fmt(values[s]), "num")
                                                                         for s in result.replay.signals)])
    doc.table(["", *result.replay.signals], rows)
    if result.replay.notes:
        doc.bullets(result.replay.notes)
    for plot in plots:
        doc.figure(plot, "Recorded readings, the replay with the initial values and with the fit (held-out part "
                         "shaded)." if plot.stem == "overlay" else "The held-out part: the fitted model's prediction.")
    if preset_path is not None:
        doc.para(f"Preset written: {preset_path.name} (eh-bench run SCENARIO --plant-params {preset_path.name}).")
    else:
        doc.para("No preset written: the fit failed.")
    doc.write(out, "identify")
    return summary


def identify_bag(bag: str | Path, bench: str, out: Path | str | None = None, *, params: Sequence[str] | None = None,
                 preset: str | None = None, signals: Sequence[str] | None = None, starts: int = 1, seed: int = 0,
                 fit_fraction: float = FIT_FRACTION, bounds: Mapping[str, tuple[float, float]] | None = None,
                 overrides: Mapping[str, Any] | None = None, name: str | None = None, max_evaluations: int = 60,
                 duration_s: float | None = None, recording: BenchRecording | None = None, jobs: int = 1,
                 progress: Callable[[str], None] = print) -> tuple[FitResult, dict | None]:
    """Read ``bag`` (or take ``recording``), fit, and with ``out`` write the outputs; (result, summary)."""
    rec = recording if recording is not None else read_bench_bag(bag)
    replay = prepare(rec, bench, preset=preset, signals=signals, fit_fraction=fit_fraction, overrides=overrides,
                     duration_s=duration_s)
    names = list(params or DEFAULT_PARAMETERS[bench])
    progress(f"identify: {bench}, {replay.ticks.size} ticks ({replay.ticks.size * 1e-3:g} s) from {bag}; "
             f"initial values from {replay.base_source}")
    for note in replay.notes:
        progress(f"  note: {note}")
    result = identify(replay, names, bounds=bounds, starts=starts, seed=seed, max_evaluations=max_evaluations,
                      jobs=jobs, progress=progress)
    summary = write_outputs(result, Path(out), str(bag), name) if out is not None else None
    return result, summary
