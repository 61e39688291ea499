"""Tests of the Guan & Pan (2008) adaptive sliding law, its projection, configuration and registry.

The law is first checked on the paper's own design model (eqs 1-8: no valve
dynamics, no friction, exact parameters, perfect measurements; a small RK4 plant
written here), then in closed loop on the bench plant (eh_plant_sim), where the
targets of docs/controllers/guan2008_asmc.md are asserted.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
from eh_controllers import registry
from eh_controllers.presets import PRESETS
from eh_controllers.laws import ControlLaw, Guan2008AdaptiveSlidingLaw, Guan2008Params, projected_step
from eh_controllers.laws.guan2008_asmc import (
    ESTIMATE_NAMES,
    PAPER_GAMMA,
    PAPER_THETA_B_SCALE,
    derive_theta,
    derive_theta_bounds,
)
from eh_controllers.laws.projection import check_bounds
from eh_controllers.trajectories import ReferenceSample, Sine

SIGNALS = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")
A = math.pi / 4 * (0.040**2 - 0.022**2)


# ------------------------------------------------------------- design-model plant
class DesignPlant:
    """The paper's design model, eqs (1)-(8): states x, v, P1, P2; ideal valve (Q ~ u), RK4 sub-steps.

    Measures x, v, the acceleration of eq. (1), P1, P2, Ps, Pr exactly.
    """

    def __init__(self, V1=2.2e-4, V2=2.5e-4, m=100.0, K=7000.0, be=7e8, Ct=1e-15, g=3.5e-8,
                 ps=6e6, pr=0.0, substeps=8):
        self.V1, self.V2, self.m, self.K, self.be, self.Ct, self.g = V1, V2, m, K, be, Ct, g
        self.ps, self.pr, self.substeps = ps, pr, substeps
        self.s = (0.0, 0.0, 0.5 * (ps + pr), 0.5 * (ps + pr))

    def _f(self, s, u):
        x, v, p1, p2 = s
        if u >= 0.0:  # eq. (5) with s(u)
            q1 = self.g * u * math.sqrt(max(self.ps - p1, 0.0))
            q2 = self.g * u * math.sqrt(max(p2 - self.pr, 0.0))
        else:
            q1 = self.g * u * math.sqrt(max(p1 - self.pr, 0.0))
            q2 = self.g * u * math.sqrt(max(self.ps - p2, 0.0))
        leak = self.Ct * (p1 - p2)
        return (
            v,
            ((p1 - p2) * A - self.K * x) / self.m,                       # (1)
            self.be / (self.V1 + A * x) * (q1 - A * v - leak),           # (2)
            self.be / (self.V2 - A * x) * (A * v + leak - q2),
        )

    def measure(self):
        x, v, p1, p2 = self.s
        return (x, v, ((p1 - p2) * A - self.K * x) / self.m, p1, p2, self.ps, self.pr)

    def step(self, u, dt):
        h = dt / self.substeps
        s = self.s
        for _ in range(self.substeps):
            k1 = self._f(s, u)
            k2 = self._f(tuple(a + 0.5 * h * b for a, b in zip(s, k1)), u)
            k3 = self._f(tuple(a + 0.5 * h * b for a, b in zip(s, k2)), u)
            k4 = self._f(tuple(a + h * b for a, b in zip(s, k3)), u)
            s = tuple(a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4))
        self.s = s


def closed_loop(law, plant, duration=12.0, dt=1e-3, traj=None, on_tick=None):
    """The bench's tick: measure at t_k, the law answers, the plant holds u over [t_k, t_k+dt]."""
    traj = Sine(0.1, 0.5) if traj is None else traj
    emax = 0.0
    for k in range(int(round(duration / dt))):
        t = k * dt
        y = plant.measure()
        ref = traj.evaluate(t)
        u = law.update(t, dict(zip(SIGNALS, (float(v) for v in y))), ref, dt)
        if t >= 2.0:
            emax = max(emax, abs(y[0] - ref.xd))
        if on_tick is not None:
            on_tick(law, u)
        plant.step(u, dt)
    return emax


def sample_signals(**kw):
    base = dict(x_m=0.0, v_m_s=0.0, a_m_s2=0.0, p1_pa=3e6, p2_pa=3e6, ps_pa=6e6, pr_pa=0.0)
    base.update(kw)
    return base


# ---------------------------------------------------------------- parameters
def test_derived_theta_reproduce_the_paper_where_it_is_consistent():
    th = Guan2008AdaptiveSlidingLaw().nominal_estimates()
    # theta2, theta4, theta5, phi2 match the paper's Fig. 7 (3293..3297, 2.36..2.46, 70, 0.034..0.042)
    assert 3293 < th["theta2"] < 3297
    assert 2.36 < th["theta4"] < 2.46
    assert th["theta5"] == pytest.approx(70.0)
    assert 0.034 < th["phi2"] < 0.035
    assert th["phi1"] == pytest.approx(2.2e-4 * 2.5e-4 / A**2)
    # theta6..9 from the stated g are 2.43e4 times the paper's (one unit factor, Fig. 7: 1700, 1491, 5937, 5942)
    for name, paper in (("theta6", 1700.0), ("theta7", 1491.0), ("theta8", 5937.0), ("theta9", 5942.0)):
        assert th[name] * PAPER_THETA_B_SCALE == pytest.approx(paper, rel=0.01)
    # eq. (10) regroups eq. (9): check one definition by hand
    eps1 = A * 7e8 / 100
    b1, b2 = 2.2e-4 / A, 2.5e-4 / A
    assert th["theta2"] == pytest.approx(eps1 * (b1 + b2) + 70 * b1 * b2)


def test_bounds_are_the_extremes_over_the_physical_box():
    law = Guan2008AdaptiveSlidingLaw()
    bounds = law.estimate_bounds()
    nominal = law.nominal_estimates()
    for name in ESTIMATE_NAMES:
        lo, hi = bounds[name]
        assert lo <= nominal[name] <= hi, name
    # theta5 = K/m: K in [5600, 8400], m in [80, 120]
    assert bounds["theta5"] == pytest.approx((5600 / 120, 8400 / 80))
    # phi1 = beta1 beta2 with beta in [L, B] = [0.2, 0.7]: [L1 L2, B1 B2]
    assert bounds["phi1"] == pytest.approx((0.04, 0.49))
    assert bounds["phi2"] == pytest.approx((-0.5, 0.5))
    # the long-pipe rig (1.7 m of 12.7 mm hose, +1.14e-4 m^3 per side) lies inside the box
    long_pipes = derive_theta(A, 100.0, 7000.0, 7e8, 1e-15, 3.5e-8, 3.5e-8, 3.34e-4, 3.64e-4)
    for name, value in long_pipes.items():
        assert bounds[name][0] <= value <= bounds[name][1], name
    # a random interior point of the box is inside too (monotone -> corners are the extremes)
    inner = derive_theta(A, 95.0, 6000.0, 8e8, 3e-15, 3.0e-8, 4.0e-8, 4e-4, 2e-4)
    for name, value in inner.items():
        assert bounds[name][0] <= value <= bounds[name][1], name
    # the same box from the standalone function
    assert derive_theta_bounds(Guan2008Params().physical_ranges()) == bounds
    with pytest.raises(ValueError, match="phi1"):
        check_bounds("phi1", 0.5, 0.4)


def test_default_rates_are_the_papers_rescaled():
    p = Guan2008Params()
    assert p.gamma_theta_a == PAPER_GAMMA["gamma_theta_a"]
    assert p.gamma_phi == PAPER_GAMMA["gamma_phi"]
    for ours, paper in zip(p.gamma_theta_b, PAPER_GAMMA["gamma_theta_b"]):
        assert ours == pytest.approx(paper / 2.43e4**2)
    assert p.robust_gain() == pytest.approx(20 + 0.05 * 1.4 / 0.01 + 0.01 / 0.01 * (0.49 + 0.7 - 0.2))


def test_configuration_round_trip_and_int_promotion():
    p = Guan2008Params.from_mapping({"lambda_per_s": 8, "gamma_phi": [1, 2], "law": "asmc", "preset": "x"})
    assert p.lambda_per_s == 8.0 and isinstance(p.lambda_per_s, float)
    assert p.gamma_phi == (1.0, 2.0)
    assert Guan2008Params.from_mapping(p.to_mapping()) == p


def test_bad_signals_are_rejected():
    law = Guan2008AdaptiveSlidingLaw()
    ref = ReferenceSample(0.0, 0.0, 0.0, 0.0)
    bad = sample_signals()
    del bad["p2_pa"]
    with pytest.raises(ValueError, match="p2_pa"):
        law.update(0.0, bad, ref, 1e-3)
    with pytest.raises(ValueError, match="a_m_s2"):
        law.update(0.0, sample_signals(a_m_s2=float("nan")), ref, 1e-3)
    with pytest.raises(ValueError, match="dt_s"):
        law.update(0.0, sample_signals(), ref, 0.0)
    # the rejected ticks left no trace: the next good tick equals a fresh law's first one
    fresh = Guan2008AdaptiveSlidingLaw()
    assert law.update(0.0, sample_signals(), ref, 1e-3) == fresh.update(0.0, sample_signals(), ref, 1e-3)


def test_contract_attributes():
    law = Guan2008AdaptiveSlidingLaw()
    assert isinstance(law, ControlLaw)
    assert law.required_signals == SIGNALS
    assert law.command_name == "valve_voltage_V"
    assert law.command_limits == (-10.0, 10.0)
    assert tuple(law.estimates()) == ESTIMATE_NAMES
    assert set(law.estimate_bounds()) == set(ESTIMATE_NAMES)
    info = law.describe()
    assert info["law"] == "guan2008_asmc" and info["parameters"]["lambda_per_s"] == 6.0


# ---------------------------------------------------------------- projection (23)
def test_projected_step():
    assert projected_step(0.5, 10.0, 0.01, 0.0, 1.0) == pytest.approx(0.6)
    assert projected_step(0.95, 10.0, 0.01, 0.0, 1.0) == 1.0         # would step past: clamped
    assert projected_step(1.0, 10.0, 0.01, 0.0, 1.0) == 1.0          # on the bound, pushing out: frozen
    assert projected_step(1.0, -10.0, 0.01, 0.0, 1.0) == pytest.approx(0.9)  # pushing in: moves
    assert projected_step(0.0, -10.0, 0.01, 0.0, 1.0) == 0.0
    assert projected_step(0.0, 10.0, 0.01, 0.0, 1.0) == pytest.approx(0.1)


def test_projection_keeps_estimates_inside_and_freezes_at_a_bound():
    """Huge rates drive every estimate onto a bound, where it stays while pushed outwards."""
    law = Guan2008AdaptiveSlidingLaw(Guan2008Params(
        gamma_theta_a=(1e9,) * 5, gamma_theta_b=(1e3,) * 4, gamma_phi=(1e6, 1e6)))
    bounds = law.estimate_bounds()
    # constant state with a large tracking error: z and a keep their signs tick after tick
    sig = sample_signals(x_m=0.02, v_m_s=0.05, a_m_s2=0.5, p1_pa=3.2e6, p2_pa=2.8e6)
    ref = ReferenceSample(0.0, 0.0, 0.0, 0.0)
    history = []
    for k in range(200):
        law.update(k * 1e-3, sig, ref, 1e-3)
        est = law.estimates()
        for name, v in est.items():
            assert bounds[name][0] <= v <= bounds[name][1], (k, name, v)
        history.append(est)
    last, before = history[-1], history[-50]
    on_bound = [n for n in ESTIMATE_NAMES if last[n] in bounds[n]]
    assert {"theta2", "phi1"} <= set(on_bound)
    for name in on_bound:  # frozen, not creeping past or chattering off the bound
        assert last[name] == before[name], name
    # flip the sign of a alone (a large reference jerk enters a, not z): phi1 leaves its bound inwards
    assert last["phi1"] == bounds["phi1"][1]
    for k in range(200, 203):
        law.update(k * 1e-3, sig, ReferenceSample(0.0, 0.0, 0.0, 1e3), 1e-3)
    assert bounds["phi1"][0] <= law.estimates()["phi1"] < bounds["phi1"][1]


# ---------------------------------------------------------------- design-model plant
def test_tracks_the_design_model_very_well():
    """Exact parameters, perfect measurements, ideal valve: well inside the paper's 2 delta / lambda^2."""
    params = Guan2008Params()  # the paper's gains (lambda = 6), physics-rescaled rates
    bound_m = 2 * params.delta / params.lambda_per_s**2  # 0.56 mm
    for adaptation in (False, True):
        law = Guan2008AdaptiveSlidingLaw(params.replace(adaptation=adaptation))
        emax = closed_loop(law, DesignPlant())
        assert emax < 0.08e-3, (adaptation, emax)
        assert emax < 0.2 * bound_m


def test_half_step_prediction_is_what_1khz_needs():
    """Naive discretisation (law at t_k, rectangle integral, s(u) of u_{k-1}) is an order of magnitude worse."""
    naive = Guan2008Params(adaptation=False, prediction="none", integral_rule="rectangle",
                           direction_switch="previous_command")
    e_naive = closed_loop(Guan2008AdaptiveSlidingLaw(naive), DesignPlant())
    e_good = closed_loop(Guan2008AdaptiveSlidingLaw(Guan2008Params(adaptation=False)), DesignPlant())
    assert e_naive > 0.4e-3  # ~0.56 mm: the O(dt) error of the zero-order hold
    assert e_good < e_naive / 5


def test_no_adapt_estimates_never_move():
    law = registry.make_law("asmc-noadapt")
    moved = []

    def check(law, _u):
        if law.estimates() != law.nominal_estimates():
            moved.append(law.estimates())

    closed_loop(law, DesignPlant(V1=3.34e-4, V2=3.64e-4), duration=3.0, on_tick=check)
    # all rates zero, adaptation left on: the same
    law = Guan2008AdaptiveSlidingLaw(Guan2008Params(gamma_theta_a=(0.0,) * 5, gamma_theta_b=(0.0,) * 4,
                                                    gamma_phi=(0.0, 0.0)))
    closed_loop(law, DesignPlant(V1=3.34e-4, V2=3.64e-4), duration=1.0, on_tick=check)
    assert not moved


def test_adaptive_estimates_stay_in_bounds_on_the_design_model_with_long_pipes():
    law = Guan2008AdaptiveSlidingLaw()
    bounds = law.estimate_bounds()
    out = []

    def check(law, u):
        assert -10.0 <= u <= 10.0
        for name, v in law.estimates().items():
            if not bounds[name][0] <= v <= bounds[name][1]:
                out.append((name, v))

    emax = closed_loop(law, DesignPlant(V1=3.34e-4, V2=3.64e-4), on_tick=check)
    assert not out
    assert emax < 0.1e-3
    assert law.estimates() != law.nominal_estimates()


def test_reset_restores_the_initial_state():
    law = Guan2008AdaptiveSlidingLaw()
    first = law.update(0.0, sample_signals(), Sine(0.1, 0.5).evaluate(0.0), 1e-3)
    closed_loop(law, DesignPlant(), duration=0.5)
    law.reset()
    assert law.estimates() == law.nominal_estimates()
    assert law.update(0.0, sample_signals(), Sine(0.1, 0.5).evaluate(0.0), 1e-3) == first


# ---------------------------------------------------------------- registry and preset
def test_registry_names_and_specs():
    assert {"asmc", "asmc-noadapt"} <= set(registry.controller_names())
    for name in ("asmc", "asmc-noadapt", "asmc-paper"):
        spec = registry.CONTROLLERS[name]
        assert spec.name == name and spec.bench == "valve_cylinder" and spec.description
        law = registry.make_law(name)
        assert isinstance(law, Guan2008AdaptiveSlidingLaw)
    assert registry.make_law("asmc").params.adaptation is True
    assert registry.make_law("asmc-noadapt").params.adaptation is False
    with pytest.raises(ValueError, match="unknown controller"):
        registry.make_law("lqr")
    with pytest.raises(ValueError, match="lamda"):
        registry.make_law("asmc", {"lamda_per_s": 3.0})
    with pytest.raises(ValueError, match="law"):
        registry.make_law("asmc", {"law": "pid"})
    assert registry.make_law("asmc", {"h_gain": 15, "preset": "asmc_guan2008"}).params.h_gain == 15.0
    # a parameter file's values passed back as overrides do not undo asmc-noadapt
    assert registry.make_law("asmc-noadapt", PRESETS.load("asmc_guan2008")).params.adaptation is False


def test_preset_is_a_ros2_parameter_file():
    path = PRESETS.path("asmc_guan2008")
    doc = yaml.safe_load(path.read_text())
    params = doc["/**/controller"]["ros__parameters"]
    assert params["law"] == "asmc" and params["preset"] == "asmc_guan2008"
    for key, value in params.items():
        if isinstance(value, list):  # ROS 2 rejects mixed int/float arrays
            assert all(isinstance(v, float) for v in value), key
    # Besides the law's parameters: which controller it configures and the experiment's
    # reference, both for the controller node (ros2 run / launch out of the box).
    assert params["controller"] == "asmc" and params["reference"]["type"] == "sine"
    Guan2008Params.from_mapping({k: v for k, v in params.items() if k not in ("controller", "reference")})
    with pytest.raises(ValueError, match="unknown preset"):
        PRESETS.path("nope")


# ---------------------------------------------------------------- bench plant, closed loop
#: max |e| of the true position on [2, 12] s, the scenarios' noise seed, as the docs state them
#: (docs/controllers/guan2008_asmc.md, "On the honest bench"); the paper: 0.08 mm adaptive,
#: 0.11 / > 2 mm without, on its own rig and readings
HONEST_BENCH_MM = {
    ("guan2008-sine", "asmc"): 0.241, ("guan2008-sine", "asmc-noadapt"): 0.931,
    ("guan2008-sine-long-pipes", "asmc"): 0.229, ("guan2008-sine-long-pipes", "asmc-noadapt"): 0.998,
}


def test_closed_loop_on_the_honest_bench_is_what_the_docs_state():
    """guan2008-sine(-long-pipes), 12 s at 1 kHz, in-process: the rig's instruments, its parameters
    off the data sheet, seal friction; scored on the true position."""
    from eh_bench.bench.inprocess import simulate
    from eh_bench.bench.scenarios import load_scenario

    errors = {}
    for (name, controller), documented_mm in HONEST_BENCH_MM.items():
        run = simulate(load_scenario(name), controller)
        errors[name, controller] = run.max_abs_error_m()
        assert errors[name, controller] * 1e3 == pytest.approx(documented_mm, rel=0.05), (name, controller)
        w = run.in_window()
        pressures = run.truth[w][:, [run.truth_names.index("p1_pa"), run.truth_names.index("p2_pa")]]
        assert 0.0 < pressures.min() and pressures.max() < 40e5  # the paper's Fig. 5 range
        assert abs(run.command).max() <= 10.0
    for name in ("guan2008-sine", "guan2008-sine-long-pipes"):
        # adaptation is what holds the honest rig: without it the error is four times larger
        assert errors[name, "asmc-noadapt"] > 3.0 * errors[name, "asmc"], name
