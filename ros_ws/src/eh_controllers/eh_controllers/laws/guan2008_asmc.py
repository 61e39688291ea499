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

"""Adaptive sliding mode control of Guan & Pan (2008), sec. 3.3, as a discrete-time law.

Design model (paper sec. 2, eqs 1-10)
-------------------------------------
States x1 = x, x2 = dx/dt, x3 = d2x/dt2 of a double-rod cylinder driven by a
4/3 servo valve (xv = l*u, eq. 5).  With the parameter groups of eq. (9)

    eps1 = A*be/m, eps2 = be*Ct/A, eps3 = K*be*Ct/(A*m), eps4 = be*g1/m,
    eps5 = be*g2/m, eps6 = K/m, beta1 = V1/A, beta2 = V2/A

and those of eq. (10)

    theta1 = eps3(beta1+beta2),  theta2 = eps1(beta1+beta2) + eps6*beta1*beta2,
    theta3 = eps2(beta1+beta2),  theta4 = eps6(beta2-beta1),  theta5 = eps6,
    theta6 = eps4*beta2,  theta7 = eps5*beta1,  theta8 = eps5,  theta9 = eps4,
    phi1 = beta1*beta2,  phi2 = beta2 - beta1,

the jerk obeys (eq. 10, disturbances d1, d2 omitted)

    (phi1 + phi2 x1 - x1^2) dx3/dt = -theta1 x1 - theta2 x2 - theta3 x3 - theta4 x1 x2
        + theta5 x1^2 x2 + [theta6 R1 + theta7 R2 + (theta8 R2 - theta9 R1) x1] u

with R1, R2 of eqs (7)-(8) from the measured pressures:
R1 = s(u)sqrt(Ps-P1) + s(-u)sqrt(P1-Pr), R2 = s(u)sqrt(P2-Pr) + s(-u)sqrt(Ps-P2),
s the unit step of eq. (4) (s(0) = 1).

Control law (eqs 24-30)
-----------------------
    z = e'' + 3 lam e' + 3 lam^2 e + lam^3 int(e)                                   (24)
    a = 3 lam x3 + 3 lam^2 x2 + lam^3 x1 - xd''' - 3 lam xd'' - 3 lam^2 xd' - lam^3 xd  (26)
    u = (u1 + u2 + u3) / (th6 R1 + th7 R2 + (th8 R2 - th9 R1) x1)                    (27)
    u1 = x1 x2 z + x1^2 a
    u2 = th1 x1 + th2 x2 + th3 x3 + th4 x1 x2 - th5 x1^2 x2 - ph1 a - 1/2 ph2 (x2 z + 2 x1 a)
    u3 = -h z - D1 (B1+B2) z/delta - D2 z/delta [B1 B2 + max(B1,B2) - max(L1,L2)]
    d/dt[th1..th5] = Proj(-Gamma1 z [x1, x2, x3, x1 x2, -x1^2 x2])                  (28)
    d/dt[th6..th9] = Proj( Gamma2 z u [R1, R2, R2 x1, -R1 x1])                      (29)
    d/dt[ph1, ph2] = Proj( Gamma3 z [a, 1/2 (x2 z + 2 x1 a)])                        (30)

with the projection of eq. (23) (``projection.projected_step``).  The signs, lost
in the text extraction of the paper, follow from its Lyapunov function
V = 1/2 (phi1 + phi2 x1 - x1^2) z^2 + 1/2 sum(theta_tilde^T Gamma^-1 theta_tilde)
(Appendix C); with exact estimates the closed loop is phi dz/dt + 1/2 dphi/dt z = -k z,
k = h + D1(B1+B2)/delta + D2/delta[...] (about 28 with the paper's gains).

Issues resolved here (details and measurements in docs/controllers/guan2008_asmc.md)
-----------------------------------------------------------------------------------
1. Parameter scaling.  theta6..theta9 computed from the paper's own g1, g2 are
   ~2.43e4 times smaller than the paper's listed ranges and Fig. 7 (theta1..theta5,
   phi1, phi2 do match).  Every nominal estimate and every projection bound is
   therefore *derived* from physical nominal parameters and an explicit range per
   physical parameter (``Guan2008Params``; bounds = min/max of eq. 9-10 over all
   corners of the physical box, exact since each theta is monotone in each
   physical parameter).  The paper's Gamma2 were tuned to its theta6..9 scaling:
   the invariant rescaling for theta -> theta/c (regressor x c) is Gamma -> Gamma/c^2,
   so the default Gamma2 is the paper's divided by c^2 = (2.43e4)^2.  The bench
   preset (config/asmc_guan2008.yaml) retunes lambda, h, B1, B2 and Gamma2 (docs).
2. Sampled data at 1 kHz.  The bench reads x(t_k) and holds u_k over
   [t_k, t_k + dt] (zero-order hold = half a sample of delay).  The options are:
   ``prediction``: "half_step" evaluates the law at t_k + dt/2 from a Taylor
   prediction of the measured state (jerk from the difference of the measured
   acceleration) and of the reference, which removes the O(dt) error of the hold;
   ``integral_rule``: "trapezoid" or "rectangle" (forward Euler) for int(e);
   ``direction_switch``: "numerator" takes s(u) in R1/R2 from the sign of the
   numerator u1+u2+u3 (exact, since the denominator is positive) rather than
   the "previous_command".  Measured: the prediction is what matters (0.56 ->
   0.05 mm on the design model); the integral rule and the switch change < 2 %.
   ``valve_inverse_hz``: the bench's valve has a 100 Hz spool (not in the paper's
   model, an equivalent delay of 2 zeta/wn = 2.2 ms, which alone costs ~2 mm); the
   law can invert a nominal second-order spool lag on its requested opening.
   ``measurement_lag_s``: the rig's DAQ filters every reading (the paper's sec. 4:
   "all measured signals are processed through a low-pass filter"), so the readings
   lag the piston by the filter's delay; the law predicts x, v, a over that delay
   (Taylor, with the jerk above) before it forms e and z. The delay is a property of
   the controller's own DAQ, known from its data sheet, not of the plant.
3. Safeguards not in the paper: the denominator of (27) is floored at
   ``denominator_floor`` * (th6_nom + th7_nom) * sqrt(Ps - Pr) (independent boxes on
   theta6..9 do not guarantee positivity), the command is clipped to +-10 V, and
   adaptation is frozen while the command saturates unless ``adapt_when_saturated``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping

import numpy as np

from eh_msgs_util.jit import kernel
from eh_msgs_util.params import param, validate_fields

from .base import LawParameters, ReferenceSample
from .projection import ProjectedAdaptiveLaw, corner_bounds

__all__ = [
    "Guan2008Params",
    "Guan2008AdaptiveSlidingLaw",
    "derive_theta",
    "derive_theta_bounds",
    "ESTIMATE_NAMES",
    "PAPER_BOUNDS",
    "PAPER_GAMMA",
    "PAPER_THETA_B_SCALE",
]

ESTIMATE_NAMES = (
    "theta1", "theta2", "theta3", "theta4", "theta5",
    "theta6", "theta7", "theta8", "theta9",
    "phi1", "phi2",
)
#: The physical parameters of eqs (9)-(10), in the order of :func:`derive_theta`'s arguments.
_PHYSICAL = ("A", "m", "K", "be", "Ct", "g1", "g2", "V1", "V2")

#: Bounds listed in the paper (sec. 4), for comparison only (theta6..9 are in the
#: paper's own, inconsistent units).
PAPER_BOUNDS = {
    "theta1": (0.015, 0.233), "theta2": (2200.0, 4700.0), "theta3": (5.7e-4, 2.1e-3),
    "theta4": (1.6, 3.4), "theta5": (47.0, 100.0), "theta6": (1000.0, 5000.0),
    "theta7": (1000.0, 5000.0), "theta8": (3960.0, 6360.0), "theta9": (3960.0, 6360.0),
    "phi1": (0.01, 0.49), "phi2": (-0.6, 0.6),
}
#: Adaptation rates of the paper (sec. 4), in its own units.
PAPER_GAMMA = {
    "gamma_theta_a": (40.0, 1e3, 0.01, 1e3, 1e3),
    "gamma_theta_b": (1e4, 1e3, 0.15, 0.15),
    "gamma_phi": (10.0, 10.0),
}
#: theta6..9 of the paper (Fig. 7 initial values ~1700, 1491, 5937, 5942) divided by
#: the same quantities derived from its stated nominal parameters (0.0699, 0.0615,
#: 0.245, 0.245): 2.43e4 for all four within 0.4 %, i.e. one unit factor.
PAPER_THETA_B_SCALE = 2.43e4

_RULES = {
    "integral_rule": ("trapezoid", "rectangle"),
    "direction_switch": ("numerator", "previous_command"),
    "prediction": ("half_step", "none"),
    "jerk_estimate": ("difference", "reference"),
}


#: Units of the adaptation rates, entry by entry: Gamma_i = (unit of theta_i) / (s * z * regressor_i)
#: with z in m/s^2 (eq. 24): theta_tilde^T Gamma^-1 theta_tilde then has the units of the
#: phi z^2 term of the Lyapunov function (Appendix C), m^4/s^4.
_GAMMA_UNITS = {
    "gamma_theta_a": "1/s^2, 1, s^2, 1/m^2, 1/m^4",
    "gamma_theta_b": "m^2/(s^2 V^2 Pa), m^2/(s^2 V^2 Pa), 1/(s^2 V^2 Pa), 1/(s^2 V^2 Pa)",
    "gamma_phi": "s^4, s^4/m^2",
}


@dataclass(frozen=True)
class Guan2008Params(LawParameters):
    """Configuration of :class:`Guan2008AdaptiveSlidingLaw` (nominal model, bounds, gains).

    Defaults: the paper's sec. 4 values (gains, nominal parameters, L, B), Gamma2
    rescaled by 1/c^2, the discrete-time fixes on, no valve compensation.  The
    bench preset ``asmc_guan2008.yaml`` holds the tuned values.

    Every physical parameter has a nominal value (initial estimate) and an explicit
    range ``[lo, hi]`` (projection box).  The chamber volumes' ranges are
    A*[L_i, B_i], the paper's Assumption 2 bounds on beta_i = V_i/A, which also
    enter the robust term u3.  Build with :meth:`from_mapping` (flat mapping, e.g. a
    ROS 2 parameter file); unknown names, wrong types and bad ranges raise
    ``ValueError`` naming the parameter.

    Start-up only (``runtime=False``): the nominal model and the ranges, which set the
    initial estimates and the projection boxes the estimates live in (L, B too).
    Everything else (gains, rates, boundary layer, the discrete-time options, the
    command limit) may change while running.
    """

    # --- nominal design model (paper sec. 4): the initial estimates, eqs (9)-(10) -----
    piston_area_m2: float = param(math.pi / 4.0 * (0.040**2 - 0.022**2), 0.0, lo_open=True, runtime=False,
                                  doc="annulus area A, 40/22 mm cylinder")
    mass_kg: float = param(100.0, 0.0, lo_open=True, runtime=False, doc="load mass m")
    spring_rate_n_m: float = param(7000.0, 0.0, runtime=False, doc="load spring K")
    bulk_modulus_pa: float = param(7.0e8, 0.0, lo_open=True, runtime=False, doc="effective bulk modulus be")
    leakage_m3_s_pa: float = param(1.0e-15, 0.0, runtime=False, doc="internal leakage Ct")
    flow_gain_1_m3_s_v_sqrtpa: float = param(3.5e-8, 0.0, lo_open=True, runtime=False, doc="valve flow gain g1")
    flow_gain_2_m3_s_v_sqrtpa: float = param(3.5e-8, 0.0, lo_open=True, runtime=False, doc="valve flow gain g2")
    volume_1_m3: float = param(2.2e-4, 0.0, lo_open=True, runtime=False, doc="chamber 1 volume at x=0, V1")
    volume_2_m3: float = param(2.5e-4, 0.0, lo_open=True, runtime=False, doc="chamber 2 volume at x=0, V2")
    # --- uncertainty ranges of the physical parameters: the projection boxes (23) ------
    mass_range_kg: tuple[float, float] = param((80.0, 120.0), 0.0, lo_open=True, range_of="mass_kg",
                                               runtime=False, doc="[lo, hi] of m (+-20 %)")
    spring_rate_range_n_m: tuple[float, float] = param((5600.0, 8400.0), 0.0, range_of="spring_rate_n_m",
                                                       runtime=False, doc="[lo, hi] of K (+-20 %)")
    bulk_modulus_range_pa: tuple[float, float] = param((4.9e8, 9.1e8), 0.0, lo_open=True, range_of="bulk_modulus_pa",
                                                       runtime=False, doc="[lo, hi] of be (+-30 %)")
    leakage_range_m3_s_pa: tuple[float, float] = param((1.0e-16, 1.0e-14), 0.0, range_of="leakage_m3_s_pa",
                                                       runtime=False, doc="[lo, hi] of Ct (x/10 .. x10)")
    flow_gain_1_range_m3_s_v_sqrtpa: tuple[float, float] = param(
        (2.8e-8, 4.2e-8), 0.0, lo_open=True, range_of="flow_gain_1_m3_s_v_sqrtpa", runtime=False,
        doc="[lo, hi] of g1 (+-20 %)")
    flow_gain_2_range_m3_s_v_sqrtpa: tuple[float, float] = param(
        (2.8e-8, 4.2e-8), 0.0, lo_open=True, range_of="flow_gain_2_m3_s_v_sqrtpa", runtime=False,
        doc="[lo, hi] of g2 (+-20 %)")
    # --- sliding surface and robust term (eqs 24, 27) --------------------------------
    lambda_per_s: float = param(6.0, 0.0, lo_open=True, doc="sliding-surface pole lambda (24)")
    h_gain: float = param(20.0, 0.0, unit="m^2/s", doc="h of u3 (27)")
    d1: float = param(0.05, 0.0, unit="m^2/s^3", doc="D1 of u3 (27): bound of |d1(t)| (Assumption 2)")
    d2: float = param(0.01, 0.0, unit="m/s^3", doc="D2 of u3 (27): bound of |d2(t)| = |dFl/dt|/m (Assumption 2)")
    delta: float = param(0.01, 0.0, lo_open=True, unit="m/s^2",
                         doc="boundary-layer width delta of u3 (27), on z (|e| -> 2 delta/lambda^2)")
    l1_m: float = param(0.2, 0.0, lo_open=True, runtime=False, doc="L1 <= beta1 = V1/A (Assumption 2)")
    l2_m: float = param(0.2, 0.0, lo_open=True, runtime=False, doc="L2 <= beta2 = V2/A (Assumption 2)")
    b1_m: float = param(0.7, 0.0, lo_open=True, runtime=False, doc="beta1 <= B1 (Assumption 2)")
    b2_m: float = param(0.7, 0.0, lo_open=True, runtime=False, doc="beta2 <= B2 (Assumption 2)")
    # --- adaptation (eqs 28-30), in the SI units of the derived theta -------------
    adaptation: bool = param(True, doc="false = all Gamma = 0 (asmc-noadapt)")
    gamma_theta_a: tuple[float, ...] = param(PAPER_GAMMA["gamma_theta_a"], 0.0, size=5,
                                             unit=_GAMMA_UNITS["gamma_theta_a"],
                                             doc="Gamma1 of (28): rates of theta1..5")
    gamma_theta_b: tuple[float, ...] = param(
        tuple(g / PAPER_THETA_B_SCALE**2 for g in PAPER_GAMMA["gamma_theta_b"]), 0.0, size=4,
        unit=_GAMMA_UNITS["gamma_theta_b"], doc="Gamma2 of (29): rates of theta6..9 (the paper's / 2.43e4^2)")
    gamma_phi: tuple[float, ...] = param(PAPER_GAMMA["gamma_phi"], 0.0, size=2, unit=_GAMMA_UNITS["gamma_phi"],
                                         doc="Gamma3 of (30): rates of phi1, phi2")
    adapt_when_saturated: bool = param(False, doc="keep adapting while |u| is clipped")
    # --- discrete-time implementation ---------------------------------------------
    integral_rule: str = param("trapezoid", choices=_RULES["integral_rule"], doc="int(e) rule of (24)")
    direction_switch: str = param("numerator", choices=_RULES["direction_switch"],
                                  doc="which u gives s(u) in R1, R2 (7)-(8)")
    prediction: str = param("half_step", choices=_RULES["prediction"], doc="evaluate the law at t_k + dt/2")
    valve_lag_s: float = param(0.0, 0.0, doc="nominal valve lag added to the prediction horizon")
    measurement_lag_s: float = param(
        0.0, 0.0, doc="lag of the DAQ's filter on every reading (0 = none): the state is predicted over it")
    valve_inverse_hz: float = param(0.0, 0.0, doc="invert a nominal spool lag of this natural frequency (0 = off)")
    valve_inverse_damping: float = param(0.7, 0.0, unit="1", doc="damping ratio of that spool lag")
    jerk_estimate: str = param("difference", choices=_RULES["jerk_estimate"], doc="jerk used by the prediction")
    denominator_floor: float = param(0.02, 0.0, unit="1",
                                     doc="floor of (27)'s denominator, relative to (th6+th7)_nom sqrt(Ps-Pr)")
    command_limit_v: float = param(10.0, 0.0, lo_open=True, doc="|u| clip (valve input range)")

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        validate_fields(self)  # types, ranges, every nominal inside its range
        for i, vol in ((1, self.volume_1_m3), (2, self.volume_2_m3)):
            lo_m = getattr(self, f"l{i}_m")
            hi_m = getattr(self, f"b{i}_m")
            if lo_m > hi_m:
                raise ValueError(f"parameter 'l{i}_m' = {lo_m!r} > 'b{i}_m' = {hi_m!r} (L{i} <= beta{i} <= B{i})")
            beta = vol / self.piston_area_m2
            if not lo_m <= beta <= hi_m:
                raise ValueError(
                    f"parameter 'volume_{i}_m3' = {vol!r} gives beta{i} = V{i}/A = {beta:.4g} m outside "
                    f"[l{i}_m, b{i}_m] = [{lo_m!r}, {hi_m!r}]"
                )

    # -------------------------------------------------------------- derived values
    def physical_nominal(self) -> dict[str, float]:
        return {
            "A": self.piston_area_m2, "m": self.mass_kg, "K": self.spring_rate_n_m,
            "be": self.bulk_modulus_pa, "Ct": self.leakage_m3_s_pa,
            "g1": self.flow_gain_1_m3_s_v_sqrtpa, "g2": self.flow_gain_2_m3_s_v_sqrtpa,
            "V1": self.volume_1_m3, "V2": self.volume_2_m3,
        }

    def physical_ranges(self) -> dict[str, tuple[float, float]]:
        A = self.piston_area_m2
        return {
            "A": (A, A), "m": self.mass_range_kg, "K": self.spring_rate_range_n_m,
            "be": self.bulk_modulus_range_pa, "Ct": self.leakage_range_m3_s_pa,
            "g1": self.flow_gain_1_range_m3_s_v_sqrtpa, "g2": self.flow_gain_2_range_m3_s_v_sqrtpa,
            "V1": (A * self.l1_m, A * self.b1_m), "V2": (A * self.l2_m, A * self.b2_m),
        }

    def robust_gain(self) -> float:
        """The gain k of u3 = -k z (27): h + D1(B1+B2)/delta + D2/delta [B1 B2 + max(B1,B2) - max(L1,L2)]."""
        b1, b2 = self.b1_m, self.b2_m
        return (
            self.h_gain
            + self.d1 * (b1 + b2) / self.delta
            + self.d2 / self.delta * (b1 * b2 + max(b1, b2) - max(self.l1_m, self.l2_m))
        )


def derive_theta(A: float, m: float, K: float, be: float, Ct: float, g1: float, g2: float,
                 V1: float, V2: float) -> dict[str, float]:
    """theta1..theta9, phi1, phi2 from physical parameters (eqs 9-10)."""
    eps1 = A * be / m
    eps2 = be * Ct / A
    eps3 = K * be * Ct / (A * m)
    eps4 = be * g1 / m
    eps5 = be * g2 / m
    eps6 = K / m
    b1 = V1 / A
    b2 = V2 / A
    return {
        "theta1": eps3 * (b1 + b2),
        "theta2": eps1 * (b1 + b2) + eps6 * b1 * b2,
        "theta3": eps2 * (b1 + b2),
        "theta4": eps6 * (b2 - b1),
        "theta5": eps6,
        "theta6": eps4 * b2,
        "theta7": eps5 * b1,
        "theta8": eps5,
        "theta9": eps4,
        "phi1": b1 * b2,
        "phi2": b2 - b1,
    }


def derive_theta_bounds(ranges: Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """Min/max of every theta, phi over all corners of the physical box (exact: monotone in each)."""
    return corner_bounds(derive_theta, ranges, _PHYSICAL, ESTIMATE_NAMES)


# Where the tick kernel finds its constants and switches (``_derive``) and keeps its state.
(_LAM_3, _LAM2_3, _LAM3, _RATE0, _K, _FLOOR, _VALVE_LAG, _MEASUREMENT_LAG, _TAU1, _TAU2,
 _UMAX) = (0, 1, 2, 3, 14, 15, 16, 17, 18, 19, 20)
_N_CONSTANTS = 21
(_JERK_FROM_DIFFERENCE, _TRAPEZOID, _HALF_STEP, _USE_NUMERATOR, _INVERT, _ADAPT,
 _ADAPT_SATURATED) = range(7)
_INTEGRAL, _E_PREV, _X3_PREV, _U_PREV, _U_PREV2, _STARTED, _LAST_Z, _LAST_OPENING = range(8)


@kernel
def _tick(x1: float, x2: float, x3m: float, p1: float, p2: float, ps: float, pr: float,
          xd: float, vd: float, ad: float, jd: float, dt_s: float, constants: np.ndarray, switches: np.ndarray,
          th: np.ndarray, boxes: np.ndarray, state: np.ndarray) -> float:
    """One tick (steps 1-7 of :class:`Guan2008AdaptiveSlidingLaw`): the valve command.

    ``th`` (the estimates, ``ESTIMATE_NAMES``) and ``state`` are updated in place,
    unless the requested opening is not finite: then it is returned and nothing is
    changed. ``boxes`` holds the projection boxes' lower and upper ends.
    """
    started = state[_STARTED] > 0.0
    x3 = x3m
    if started:
        jerk = (x3m - state[_X3_PREV]) / dt_s if switches[_JERK_FROM_DIFFERENCE] else jd
    else:
        jerk = jd
    # --- the readings lag the piston by the DAQ filter's delay: predict them over it
    lag = constants[_MEASUREMENT_LAG]
    if lag > 0.0:
        x1 = x1 + lag * (x2 + 0.5 * lag * (x3 + lag * jerk / 3.0))
        x2 = x2 + lag * (x3 + 0.5 * lag * jerk)
        x3 = x3 + lag * jerk

    # --- int(e) of eq. (24) up to t_k from the samples e_0..e_k ---------------
    e_k = x1 - xd
    if started:
        if switches[_TRAPEZOID]:
            integral = state[_INTEGRAL] + 0.5 * (state[_E_PREV] + e_k) * dt_s
        else:  # rectangle (forward Euler): I_k = I_{k-1} + e_{k-1} dt
            integral = state[_INTEGRAL] + state[_E_PREV] * dt_s
    else:
        integral = 0.0

    # --- evaluate at t_k + H: H = dt/2 is the mean of the zero-order hold -----
    hh = (0.5 * dt_s if switches[_HALF_STEP] else 0.0) + constants[_VALVE_LAG]
    if hh > 0.0:
        x1 = x1 + hh * (x2 + 0.5 * hh * (x3 + hh * jerk / 3.0))
        x2 = x2 + hh * (x3 + 0.5 * hh * jerk)
        x3 = x3 + hh * jerk
        xd = xd + hh * (vd + 0.5 * hh * (ad + hh * jd / 3.0))
        vd = vd + hh * (ad + 0.5 * hh * jd)
        ad = ad + hh * jd
        e = x1 - xd
        zi = integral + 0.5 * (e_k + e) * hh
    else:
        e = e_k
        zi = integral

    # --- sliding surface (24) and a (26) -----------------------------------------
    lam_3 = constants[_LAM_3]     # 3 lam
    lam2_3 = constants[_LAM2_3]   # 3 lam^2
    lam3 = constants[_LAM3]       # lam^3
    z = (x3 - ad) + lam_3 * (x2 - vd) + lam2_3 * e + lam3 * zi
    a = lam_3 * x3 + lam2_3 * x2 + lam3 * x1 - jd - lam_3 * ad - lam2_3 * vd - lam3 * xd

    # --- numerator of (27): u1 + u2 + u3 -------------------------------------------
    x1x2 = x1 * x2
    x1sq = x1 * x1
    w = x2 * z + 2.0 * x1 * a  # bracket of the phi2 terms in u2 and (30)
    u1 = x1x2 * z + x1sq * a
    u2 = (th[0] * x1 + th[1] * x2 + th[2] * x3 + th[3] * x1x2 - th[4] * x1sq * x2
          - th[9] * a - 0.5 * th[10] * w)
    u3 = -constants[_K] * z
    num = u1 + u2 + u3

    # --- s(u) and R1, R2, eqs (4), (7), (8) ------------------------------------------
    positive = (num >= 0.0) if switches[_USE_NUMERATOR] else (state[_U_PREV] >= 0.0)
    if positive:
        r1 = math.sqrt(ps - p1) if ps > p1 else 0.0
        r2 = math.sqrt(p2 - pr) if p2 > pr else 0.0
    else:
        r1 = math.sqrt(p1 - pr) if p1 > pr else 0.0
        r2 = math.sqrt(ps - p2) if ps > p2 else 0.0

    # --- u, eq. (27) --------------------------------------------------------------------
    den = th[5] * r1 + th[6] * r2 + (th[7] * r2 - th[8] * r1) * x1
    supply = ps - pr
    floor = constants[_FLOOR] * math.sqrt(supply) if supply > 0.0 else 0.0
    if den < floor:
        den = floor
    if den < 1e-12:
        den = 1e-12
    u_raw = num / den
    if not math.isfinite(u_raw):
        return u_raw
    umax = constants[_UMAX]
    u = umax if u_raw > umax else (-umax if u_raw < -umax else u_raw)

    # --- adaptation (28)-(30), projection (23): Euler step clamped to the box ------
    if switches[_ADAPT] and (u == u_raw or switches[_ADAPT_SATURATED]):
        g = constants[_RATE0:_RATE0 + 11]  # -Gamma1, Gamma2, Gamma3 with their signs
        zu = z * u
        rates = np.empty(11)
        rates[0] = g[0] * z * x1                    # (28)
        rates[1] = g[1] * z * x2
        rates[2] = g[2] * z * x3
        rates[3] = g[3] * z * x1x2
        rates[4] = g[4] * z * x1sq * x2
        rates[5] = g[5] * zu * r1                   # (29)
        rates[6] = g[6] * zu * r2
        rates[7] = g[7] * zu * r2 * x1
        rates[8] = g[8] * zu * r1 * x1
        rates[9] = g[9] * z * a                     # (30)
        rates[10] = g[10] * z * 0.5 * w
        for i in range(11):
            v = th[i] + dt_s * rates[i]
            th[i] = boxes[1, i] if v > boxes[1, i] else (boxes[0, i] if v < boxes[0, i] else v)

    # --- optional inversion of the nominal spool lag --------------------------------
    command = u
    u_prev = state[_U_PREV]
    if switches[_INVERT]:
        if started:
            du = (u - u_prev) / dt_s
            ddu = (u - 2.0 * u_prev + state[_U_PREV2]) / (dt_s * dt_s)
        else:
            du = ddu = 0.0
            u_prev = u
        command = u + constants[_TAU1] * du + constants[_TAU2] * ddu
        command = umax if command > umax else (-umax if command < -umax else command)

    # --- commit the state of this tick ------------------------------------------------
    state[_INTEGRAL] = integral
    state[_E_PREV] = e_k
    state[_X3_PREV] = x3m
    state[_U_PREV2] = u_prev
    state[_U_PREV] = u
    state[_STARTED] = 1.0
    state[_LAST_Z] = z
    state[_LAST_OPENING] = u
    return command


class Guan2008AdaptiveSlidingLaw(ProjectedAdaptiveLaw[Guan2008Params]):
    """Guan & Pan (2008) adaptive sliding mode position control of a valve-driven cylinder.

    ``update`` reads x, v, a, P1, P2, Ps, Pr measured at t_k and returns the valve
    voltage held over [t_k, t_k + dt].  One tick:

    1. int(e) up to t_k (trapezoid or rectangle rule);
    2. optional prediction of state and reference to t_k + H, H = dt/2 (the mean
       of the zero-order hold) + ``valve_lag_s``;
    3. z (24), a (26), u1, u2, u3 and their sum, the numerator of (27);
    4. s(u) for R1, R2 (7)-(8) from the sign of the numerator (or of u_{k-1});
    5. u = numerator / denominator (27), floored denominator, clipped to +-10 V:
       this is the valve *opening* the law asks for;
    6. adaptation (28)-(30) with the projection (23), explicit Euler + clamp, using
       this tick's z, u and regressors (estimates of tick k are used for u_k);
    7. optional inversion of a nominal second-order spool lag
       (``valve_inverse_hz``): command = u + 2 zeta/wn du/dt + 1/wn^2 d2u/dt2 with
       backward differences of the requested opening, clipped to +-10 V.

    The tick is a kernel (``eh_msgs_util.jit``): compiled by numba where it is
    installed, this Python source otherwise, the same floats bit for bit.
    """

    name = "guan2008_asmc"
    required_signals = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")
    command_name = "valve_voltage_V"
    command_limits = (-10.0, 10.0)
    estimate_names = ESTIMATE_NAMES

    params_class = Guan2008Params

    def _derive(self) -> None:
        """Every constant ``update`` uses, and the nominal estimates ``reset`` starts from."""
        p = self.params
        self.command_limits = (-p.command_limit_v, p.command_limit_v)
        # initial estimates: eqs (9)-(10) at the nominal physical parameters; boxes of the projection (23)
        self._set_estimate_boxes(derive_theta(**p.physical_nominal()), derive_theta_bounds(p.physical_ranges()))
        rates = (*p.gamma_theta_a, *p.gamma_theta_b, *p.gamma_phi)
        g = [rate if p.adaptation else 0.0 for rate in rates]
        lam = p.lambda_per_s
        if p.valve_inverse_hz > 0.0:
            wn = 2.0 * math.pi * p.valve_inverse_hz
            tau1, tau2 = 2.0 * p.valve_inverse_damping / wn, 1.0 / (wn * wn)
        else:
            tau1 = tau2 = 0.0
        constants = np.empty(_N_CONSTANTS)
        # the left factors of (24), (26): 3 lam, 3 lam^2, lam^3 (lam^2 = lam * lam, lam^3 = lam^2 * lam)
        constants[_LAM_3:_LAM3 + 1] = (3.0 * lam, 3.0 * (lam * lam), lam * lam * lam)
        # the signed left factors of the update laws (28)-(30)
        constants[_RATE0:_RATE0 + 11] = (-g[0], -g[1], -g[2], -g[3], g[4], g[5], g[6], g[7], -g[8], g[9], g[10])
        constants[_K] = p.robust_gain()
        constants[_FLOOR] = p.denominator_floor * (self._nominal["theta6"] + self._nominal["theta7"])
        constants[_VALVE_LAG] = p.valve_lag_s
        constants[_MEASUREMENT_LAG] = p.measurement_lag_s
        constants[_TAU1] = tau1
        constants[_TAU2] = tau2
        constants[_UMAX] = p.command_limit_v
        self._constants = constants
        switches = np.zeros(7, dtype=np.bool_)
        switches[_JERK_FROM_DIFFERENCE] = p.jerk_estimate == "difference"
        switches[_TRAPEZOID] = p.integral_rule == "trapezoid"
        switches[_HALF_STEP] = p.prediction == "half_step"
        switches[_USE_NUMERATOR] = p.direction_switch == "numerator"
        switches[_INVERT] = p.valve_inverse_hz > 0.0
        switches[_ADAPT] = any(rate > 0.0 for rate in g)
        switches[_ADAPT_SATURATED] = p.adapt_when_saturated
        self._switches = switches
        self._boxes = np.array([self._lo, self._hi])

    # ------------------------------------------------------------------ contract
    def reset(self) -> None:
        self._th = np.array(self._nominal_vector())
        #: int(e), e, x3 and u of the last tick, u of the one before, whether one ran; z and opening (diagnostics)
        self._state = np.zeros(8)

    def estimate_values(self) -> tuple[float, ...]:
        """theta1..theta9, phi1, phi2 (``ESTIMATE_NAMES``)."""
        return tuple(self._th.tolist())

    @property
    def last_z(self) -> float:
        """The sliding variable z (24) of the last tick."""
        return float(self._state[_LAST_Z])

    @property
    def last_opening(self) -> float:
        """The valve opening the last tick asked for, before any lag inversion."""
        return float(self._state[_LAST_OPENING])

    def update(self, t_s: float, signals: Mapping[str, float], ref: ReferenceSample, dt_s: float) -> float:
        try:
            x1 = float(signals["x_m"])
            x2 = float(signals["v_m_s"])
            x3m = float(signals["a_m_s2"])
            p1 = float(signals["p1_pa"])
            p2 = float(signals["p2_pa"])
            ps = float(signals["ps_pa"])
            pr = float(signals["pr_pa"])
        except (KeyError, TypeError, ValueError):
            raise self._signal_error(signals) from None
        if not (dt_s > 0.0 and math.isfinite(dt_s)):
            raise ValueError(f"{self.name}: dt_s must be finite and > 0, got {dt_s!r}")
        command = float(_tick(x1, x2, x3m, p1, p2, ps, pr, ref.xd, ref.xd_dot, ref.xd_ddot, ref.xd_dddot, dt_s,
                              self._constants, self._switches, self._th, self._boxes, self._state))
        if not math.isfinite(command):
            raise self._signal_error(signals)
        return command
