"""Tests of the Huang & Tsai (2008) FAT-based AMSSC law, its configuration, registry names and closed loop.

The law is checked equation by equation against a restatement of sec. III, then on
the paper's own design model (eq. 2: x1' = x2, x2' = F(t) + G x3, x3' = u), then in
closed loop on the pneumatic bench plant over the paper's 50 s experiment
(scenario huang2008-step), where the targets of docs/controllers/huang2008_fat_amssc.md
are asserted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
from eh_controllers import registry
from eh_controllers.presets import PRESETS
from eh_controllers.laws.base import ControlLaw
from eh_controllers.laws.huang2008_fat_amssc import (
    PAPER_GAINS,
    Huang2008FatAmsscLaw,
    Huang2008Params,
    estimate_names,
    fourier_basis,
)
from eh_controllers.trajectories import FifthOrderMove, ReferenceSample

DT = 1e-3
MOVE = FifthOrderMove(0.0, 0.5, 0.0, 1.0)  # the paper's xd = 0.5 (10 t^3 - 15 t^4 + 6 t^5)
PLANT_SIGNALS = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "payload_kg")


class OnlyPositionAndVelocity(Mapping):
    """Every plant signal is present, but reading anything other than x and v fails the test."""

    def __init__(self, values: Mapping[str, float]) -> None:
        self._values = dict(values)

    def __getitem__(self, key):
        if key not in ("x_m", "v_m_s"):
            raise AssertionError(f"the law read {key!r}")
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)


def law(**kw) -> Huang2008FatAmsscLaw:
    return Huang2008FatAmsscLaw(Huang2008Params(**kw))


# ------------------------------------------------------------------ contract
def test_contract_attributes():
    a = law()
    assert isinstance(a, ControlLaw)
    assert a.name == "huang2008_fat_amssc"
    assert a.required_signals == ("x_m", "v_m_s")
    assert a.command_name == "valve_voltage_V" and a.command_limits == (0.0, 10.0)
    names = tuple(a.estimates())
    assert names == estimate_names(7) and len(names) == 24
    assert names[:7] == tuple(f"wF_{i}" for i in range(7)) and names[7] == "wG_0" and names[14] == "w3_0"
    assert names[21:] == ("F_hat", "GV_hat", "x3du_hat")
    assert a.estimate_bounds() == {}
    info = a.describe()
    assert info["required_signals"] == ["x_m", "v_m_s"] and info["parameters"]["k1_per_s"] == 1000.0


def test_the_law_never_reads_a_pressure_or_any_other_signal():
    """Closed loop on the pneumatic plant for 1.5 s, handed every signal the plant measures."""
    from eh_plant_sim.models.pneumatic_cylinder import PneumaticCylinderModel

    plant = PneumaticCylinderModel()
    assert plant.signal_names == PLANT_SIGNALS
    a = registry.make_law("fat-amssc")
    for k in range(1500):
        y = plant.measure()
        u = a.update(k * DT, OnlyPositionAndVelocity(zip(PLANT_SIGNALS, y.tolist())), MOVE.evaluate(k * DT), DT)
        plant.step(u, DT)
    assert plant.true_state()["x_m"] > 0.4  # it did control the piston


# ---------------------------------------------------------------- the equations
def test_fourier_basis_and_its_derivative():
    w = 0.37
    for t in (0.0, 1.3, 20.0):
        z, dz = fourier_basis(t, w, 7)
        expect = [1.0] + [f(j * w * t) for j in (1, 2, 3) for f in (math.cos, math.sin)]
        np.testing.assert_allclose(z, expect, rtol=0, atol=1e-12)
        zp, _ = fourier_basis(t + 1e-6, w, 7)
        zm, _ = fourier_basis(t - 1e-6, w, 7)
        np.testing.assert_allclose(dz, (np.array(zp) - np.array(zm)) / 2e-6, rtol=0, atol=1e-8)
    assert fourier_basis(2.0, w, 1) == ([1.0], [0.0])
    assert len(fourier_basis(2.0, w, 11)[0]) == 11


def paper_tick(p: Huang2008Params, t, x1, x2, ref, x3, wf, wg, w3, dt):
    """Restatement of sec. III for one tick: returns (u, new x3, new wF, new wg, new w3)."""
    k1, k2, k3, c = p.k1_per_s, p.k2_per_s, p.k3_per_s, p.c_gain
    w = p.basis_frequency_rad_s
    z = np.array([1.0, math.cos(w * t), math.sin(w * t), math.cos(2 * w * t), math.sin(2 * w * t),
                  math.cos(3 * w * t), math.sin(3 * w * t)])
    dz = np.array([0.0, -w * math.sin(w * t), w * math.cos(w * t), -2 * w * math.sin(2 * w * t),
                   2 * w * math.cos(2 * w * t), -3 * w * math.sin(3 * w * t), 3 * w * math.cos(3 * w * t)])
    s1 = x1 - ref.xd                                        # (3)
    x2d = ref.xd_dot - k1 * s1
    s2 = x2 - x2d
    F = wf @ z
    x3d = (-F + ref.xd_ddot - k1 * (x2 - ref.xd_dot) - k2 * s2) / c   # (4c) with GN + GV_hat = c
    s3 = x3 - x3d                                           # (5)
    dwf = (z * s2 - p.sigma_2 * wf) / p.q_f                 # (17)
    dwg = (z * s2 * x3 - p.sigma_2 * wg) / p.q_g            # (17)
    dw3 = (z * s3 - p.sigma_3 * w3) / p.q_3                 # (10)
    dF = dwf @ z + wf @ dz
    x3dk = (-dF + ref.xd_dddot + (k1 + k2) * ref.xd_ddot - k1 * k2 * (x2 - ref.xd_dot)) / c
    u = x3dk - w3 @ z - k3 * s3                             # (6)
    command = min(max(p.valve_null_voltage_v + p.output_gain_v * u, 0.0), 10.0)
    applied = (command - p.valve_null_voltage_v) / p.output_gain_v
    return command, x3 + applied * dt, wf + dt * dwf, wg + dt * dwg, w3 + dt * dw3


@pytest.mark.parametrize("controller, t0, noise", [
    ("fat-amssc", 0.05, 1e-5),         # during the move: every reference derivative enters
    ("fat-amssc-paper", 1.2, 1e-9),    # the paper's gains ask ~(k1 + k2) xd'' = 3000 V during the move: hold
])
def test_ticks_match_a_restatement_of_the_papers_equations(controller, t0, noise):
    a = registry.make_law(controller)
    p = a.params
    rng = np.random.default_rng(3)
    x3, wf, wg, w3 = 0.0, np.array(p.initial_weights_f), np.array(p.initial_weights_g), np.array(p.initial_weights_3)
    inside = 0
    for k in range(400):
        t = t0 + k * DT
        ref = MOVE.evaluate(t)
        x1 = ref.xd + rng.normal(0, noise)
        x2 = ref.xd_dot + rng.normal(0, noise)
        expect, x3, wf, wg, w3 = paper_tick(p, t, x1, x2, ref, x3, wf, wg, w3, DT)
        cmd = a.update(t, {"x_m": x1, "v_m_s": x2}, ref, DT)
        assert cmd == pytest.approx(expect, rel=1e-9, abs=1e-9)
        assert a.x3 == pytest.approx(x3, rel=1e-9, abs=1e-12)
        inside += 0.0 < cmd < 10.0
    assert inside > 100  # the comparison covers unclipped commands, not just the limits
    est = a.estimates()
    np.testing.assert_allclose([est[f"wF_{i}"] for i in range(7)], wf, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose([est[f"wG_{i}"] for i in range(7)], wg, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose([est[f"w3_{i}"] for i in range(7)], w3, rtol=1e-9, atol=1e-12)


def test_x3_integrates_the_command_actually_applied():
    """A large error saturates the valve: x3 grows by the clipped u (no wind-up of the controller's own state)."""
    a = law(output_gain_v=2.0)
    ref = ReferenceSample(0.5, 0.0, 0.0, 0.0)
    cmd = a.update(0.0, {"x_m": 0.0, "v_m_s": 0.0}, ref, DT)
    assert cmd == 10.0 and a.last_u > 1e3          # requested far beyond the valve's range
    assert a.x3 == pytest.approx((10.0 - 5.0) / 2.0 * DT)
    cmd = law().update(0.0, {"x_m": 1.0, "v_m_s": 0.0}, ref, DT)
    assert cmd == 0.0


def test_gv_estimate_does_not_change_the_command():
    """GN = c - GV_hat (the paper's choice) cancels GV_hat from x3d and x3dk: wg is reported, not used."""
    rng = np.random.default_rng(5)
    a, b = law(), law(initial_weights_g=(40.0, -3.0, 2.0, 0.0, 1.0, 0.0, -7.0))
    for k in range(300):
        t = k * DT
        ref = MOVE.evaluate(t)
        s = {"x_m": ref.xd + rng.normal(0, 2e-5), "v_m_s": ref.xd_dot + rng.normal(0, 1e-4)}
        assert a.update(t, s, ref, DT) == b.update(t, s, ref, DT)
    assert a.estimates()["GV_hat"] != b.estimates()["GV_hat"]


def test_sigma_modification_pulls_idle_weights_back():
    """With s2 = s3 = 0 held, wF' = -sigma2/QF wF: the weights decay at the rate sigma/q."""
    a = law(q_f=2.0, q_g=2.0, q_3=1e9, sigma_2=0.5, initial_weights_f=(4.0, 0, 0, 0, 0, 0, 0))
    # x1 = xd, x2 = x2d so s1 = s2 = 0; x3 - x3d is kept ~0 by starting from the matching x3
    ref = ReferenceSample(0.2, 0.0, 0.0, 0.0)
    w0 = a.estimates()["wF_0"]
    for k in range(1000):
        a.update(k * DT, {"x_m": 0.2, "v_m_s": 0.0}, ref, DT)
    assert a.estimates()["wF_0"] == pytest.approx(w0 * (1 - DT * 0.5 / 2.0) ** 1000, rel=1e-9)


def test_adaptation_off_keeps_the_initial_weights():
    a = law(adaptation=False)
    w0 = a.estimates()
    for k in range(200):
        a.update(k * DT, {"x_m": 0.01 * k * DT, "v_m_s": 0.01}, MOVE.evaluate(k * DT), DT)
    after = a.estimates()
    assert all(after[n] == w0[n] for n in estimate_names(7)[:21])


def test_command_is_always_finite_and_inside_the_valve_range():
    rng = np.random.default_rng(11)
    for controller in ("fat-amssc", "fat-amssc-paper"):
        a = registry.make_law(controller)
        for k in range(3000):
            t = k * DT
            s = {"x_m": rng.choice([rng.uniform(-0.1, 1.1), 0.0, 1.0]), "v_m_s": rng.uniform(-3.0, 3.0)}
            u = a.update(t, s, MOVE.evaluate(t), DT)
            assert math.isfinite(u) and 0.0 <= u <= 10.0
            assert all(math.isfinite(v) for v in a.estimates().values())


def test_bad_signals_are_rejected_naming_them():
    a = law()
    ref = MOVE.evaluate(0.0)
    with pytest.raises(ValueError, match="v_m_s"):
        a.update(0.0, {"x_m": 0.0}, ref, DT)
    with pytest.raises(ValueError, match="x_m"):
        a.update(0.0, {"x_m": float("nan"), "v_m_s": 0.0}, ref, DT)
    with pytest.raises(ValueError, match="v_m_s"):
        a.update(0.0, {"x_m": 0.0, "v_m_s": "fast"}, ref, DT)
    with pytest.raises(ValueError, match="dt_s"):
        a.update(0.0, {"x_m": 0.0, "v_m_s": 0.0}, ref, 0.0)


def test_reset_restores_the_initial_state():
    a = registry.make_law("fat-amssc")
    first = [a.update(k * DT, {"x_m": 0.0, "v_m_s": 0.0}, MOVE.evaluate(k * DT), DT) for k in range(50)]
    a.reset()
    assert a.x3 == 0.0 and a.estimates()["wF_0"] == 1.0
    again = [a.update(k * DT, {"x_m": 0.0, "v_m_s": 0.0}, MOVE.evaluate(k * DT), DT) for k in range(50)]
    assert again == first


# ----------------------------------------------------------------- configuration
def test_defaults_are_the_papers_gains():
    p = Huang2008Params()
    for name, value in PAPER_GAINS.items():
        assert getattr(p, name) == value, name
    assert (p.k1_per_s, p.k2_per_s, p.k3_per_s, p.c_gain) == (1000.0, 100.0, 2.0, 1.0)
    assert p.fourier_terms == 7 and p.initial_weights_f == (1.0, 0, 0, 0, 0, 0, 0)
    assert (p.valve_null_voltage_v, p.output_gain_v) == (5.0, 1.0)
    assert Huang2008Params.from_mapping(p.to_mapping()) == p
    assert Huang2008Params.from_mapping({"k1_per_s": 10}).k1_per_s == 10.0
    five = Huang2008Params.from_mapping({"fourier_terms": 5})
    assert five.initial_weights_3 == (1.0, 0.0, 0.0, 0.0, 0.0) and len(law(**five.to_mapping()).estimates()) == 18


def test_registry_names_and_preset():
    assert {"fat-amssc", "fat-amssc-paper"} <= set(registry.controller_names())
    for name in ("fat-amssc", "fat-amssc-paper"):
        spec = registry.controller_spec(name)
        assert spec.bench == "pneumatic_cylinder" and spec.law == "huang2008_fat_amssc"
        assert isinstance(registry.make_law(name), Huang2008FatAmsscLaw)
    paper = registry.make_law("fat-amssc-paper").params
    tuned = registry.make_law("fat-amssc").params
    for key, value in PAPER_GAINS.items():
        assert getattr(paper, key) == value
    # the two differ only in the paper's stated gains
    assert {k for k in paper.to_mapping() if paper.to_mapping()[k] != tuned.to_mapping()[k]} <= set(PAPER_GAINS)
    assert registry.make_law("fat-amssc", {"k3_per_s": 7.0}).params.k3_per_s == 7.0


def test_preset_is_a_complete_ros2_parameter_file():
    path = PRESETS.path("fat_amssc_huang2008")
    doc = yaml.safe_load(path.read_text())
    flat = doc["/**/controller"]["ros__parameters"]
    assert flat["preset"] == "fat_amssc_huang2008" and flat["law"] == "huang2008_fat_amssc"
    fields = set(Huang2008Params().to_mapping())
    assert flat["controller"] == "fat-amssc" and flat["reference"]["type"] == "fifth_order_move"
    flat = {k: v for k, v in flat.items() if k not in ("controller", "reference")}
    assert set(flat) - {"preset", "law"} == fields
    for key, value in flat.items():  # ROS 2 infers the type from the literal: floats must carry a '.'
        default = getattr(Huang2008Params(), key, None)
        if isinstance(default, float):
            assert isinstance(value, float), key
        if isinstance(default, tuple):
            assert all(isinstance(v, float) for v in value), key


# ----------------------------------------------------------- the paper's design model
class DesignModel:
    """Eq. (2): x1' = x2, x2' = F(t) + G x3, x3' = u, u = valve input - 5 V; exact x and v, RK4 sub-steps."""

    def __init__(self, G: float, F) -> None:
        self.G, self.F, self.s, self.t = G, F, [0.0, 0.0, 0.0], 0.0

    def step(self, command: float, dt: float, n: int = 4) -> None:
        u, h = command - 5.0, dt / n

        def f(t, s):
            return [s[1], self.F(t) + self.G * s[2], u]

        for _ in range(n):
            s, t = self.s, self.t
            k1 = f(t, s)
            k2 = f(t + h / 2, [a + h / 2 * b for a, b in zip(s, k1)])
            k3 = f(t + h / 2, [a + h / 2 * b for a, b in zip(s, k2)])
            k4 = f(t + h, [a + h * b for a, b in zip(s, k3)])
            self.s = [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]
            self.t += h


#: The design rule's gains (docs/controllers/huang2008_fat_amssc.md: triple pole p = 60 rad/s at
#: G/c = 0.5), the start point of the shipped tuning (docs/tuning.md).
DESIGN_RULE_GAINS = {"k1_per_s": 74.415, "k2_per_s": 32.251, "k3_per_s": 180.0, "q_f": 2.0e-03, "sigma_2": 1.0e-05}


def _run_design_model(G: float, overrides: dict | None = None) -> tuple[float, float]:
    """Max |e| over the run and after the move (t >= 3 s) on eq. (2) with a slowly varying F(t)."""
    plant = DesignModel(G, lambda t: -2.0 + 0.5 * math.sin(0.3 * t))
    a = registry.make_law("fat-amssc", overrides) if overrides else registry.make_law("fat-amssc")
    worst_late = worst = 0.0
    for k in range(15000):
        t = k * DT
        u = a.update(t, {"x_m": plant.s[0], "v_m_s": plant.s[1]}, MOVE.evaluate(t), DT)
        plant.step(u, DT)
        e = abs(plant.s[0] - MOVE.evaluate(plant.t).xd)
        worst = max(worst, e)
        if plant.t >= 3.0:
            worst_late = max(worst_late, e)
        if not e < 1.0:  # lost: no need to integrate the divergence
            return math.inf, math.inf
    return worst, worst_late


@pytest.mark.parametrize("G", [150.0, 300.0, 600.0])
def test_the_design_rule_gains_track_the_papers_design_model(G):
    """The design rule's gains on eq. (2), G = c/2 .. 2c: micrometres after the move."""
    worst, worst_late = _run_design_model(G, DESIGN_RULE_GAINS)
    assert worst < 2e-3 and worst_late < 1e-5, (worst, worst_late)


@pytest.mark.parametrize("G", [300.0, 600.0])
def test_the_shipped_tuning_tracks_the_papers_design_model_from_G_equal_c(G):
    """The shipped (tuned) gains on eq. (2), G = c .. 2c: micrometres after the move."""
    worst, worst_late = _run_design_model(G)
    assert worst < 2e-3 and worst_late < 1e-5, (worst, worst_late)


def test_the_shipped_tuning_loses_the_design_model_at_G_half_c():
    """A finding, kept so that a retuning that changes it is noticed: the tuning (lower k3, k2) is
    fitted to the rig, and on the design model at G = c/2, which the design rule held, it diverges."""
    worst, _late = _run_design_model(150.0)
    assert worst == math.inf


# ------------------------------------------------------- closed loop on the bench plant
def _window_figures(run):
    e = run.tracking_error()
    win = run.in_window()
    w = run.estimates[:, :21]
    u = run.command
    return {
        "max_abs_error_m": run.max_abs_error_m(),
        "max_abs_error_whole_run_m": float(np.max(np.abs(e))),
        "max_abs_weight": float(np.max(np.abs(w))),
        "estimates_finite": bool(np.isfinite(run.estimates).all()),
        "u_min": float(u.min()), "u_max": float(u.max()),
        "u_finite": bool(np.isfinite(u).all()),
        "saturated_in_window": float(np.mean((u[win] <= 0.0) | (u[win] >= 10.0))),
        "u_std_in_window": float(np.std(u[win])),
    }


@pytest.fixture(scope="module")
def huang2008_runs():
    from eh_bench.bench.inprocess import simulate
    from eh_bench.bench.scenarios import load_scenario

    scenario = load_scenario("huang2008-step")
    assert scenario.duration_s == 50.0 and scenario.evaluation_window_s == (3.0, 50.0)
    return {c: _window_figures(simulate(scenario, c)) for c in ("fat-amssc", "fat-amssc-paper")}


def test_closed_loop_huang2008_step_bench_tuned(huang2008_runs):
    """The 50 s experiment (Fig. 2): |e| <= 1 mm from t = 3 s, bounded weights, a smooth valve command.

    Measured (docs/controllers/huang2008_fat_amssc.md): 0.095 mm on [3, 50] s, 5.2 mm during the
    move, largest weight ~108 (F_hat ~ -426), command 3.5 .. 8.2 V, never clipped after 3 s.
    """
    r = huang2008_runs["fat-amssc"]
    assert r["max_abs_error_m"] <= 1.0e-3, r
    assert r["max_abs_error_whole_run_m"] < 0.02, r
    assert r["estimates_finite"] and r["max_abs_weight"] < 1e3, r
    assert r["u_finite"] and 0.0 <= r["u_min"] and r["u_max"] <= 10.0
    assert r["saturated_in_window"] == 0.0 and r["u_std_in_window"] < 0.3, r


def test_closed_loop_huang2008_step_papers_gains(huang2008_runs):
    """The paper's gains also hold 1 mm here, but as a valve-saturating limit cycle (pulses of 0 / 10 V)."""
    r = huang2008_runs["fat-amssc-paper"]
    assert r["max_abs_error_m"] <= 1.0e-3, r
    assert r["estimates_finite"] and r["u_finite"]
    assert r["saturated_in_window"] > 0.01 and r["u_std_in_window"] > 0.5, r
    assert r["max_abs_error_whole_run_m"] > 3 * huang2008_runs["fat-amssc"]["max_abs_error_whole_run_m"]
