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

"""Integration pieces shared by the plant models.

* :func:`second_order_lag_transition`: exact zero-order-hold discretisation of a linear
  second-order lag (servo-valve spool, motor current loop, ...). The plant integrates
  such a linear, input-driven subsystem exactly and feeds its state to the nonlinear
  part at the Runge-Kutta stage times, so the lag's (fast) pole never limits the
  explicit step size.
* :func:`substep_count`: number of equal sub-steps for an explicit RK4 step of length
  ``dt`` from a maximum step and a stiffness estimate.
* :func:`rk4_step`: a generic classical Runge-Kutta step on lists of floats, for
  models where speed is not critical (reference implementation and later plants).
* :func:`end_stop` and :func:`within`: the hard limits a model applies after each
  sub-step (the piston at its stops, pressures within their physical bounds); kernels,
  so that the models' compiled sub-step loops call them compiled.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable, Sequence

from eh_msgs_util.jit import kernel

__all__ = ["second_order_lag_transition", "substep_count", "rk4_step", "end_stop", "within", "RK4_STABILITY_REAL"]

#: Classical RK4 is stable for real eigenvalues h*lambda in [-2.785, 0].
RK4_STABILITY_REAL = 2.785


def second_order_lag_transition(omega_n: float, zeta: float, h: float) -> tuple[float, float, float, float]:
    """Transition matrix Phi(h) = expm(M h), M = [[0, 1], [-wn^2, -2 zeta wn]].

    For y'' + 2 zeta wn y' + wn^2 (y - u) = 0 with u constant over the step and
    e = y - u: [e, y'](t + h) = Phi(h) [e, y'](t). Returns (p11, p12, p21, p22).
    Closed form e^{Mh} = e^{tau h/2}[(cosh(s h) - tau/2 sinh(s h)/s) I + sinh(s h)/s M],
    tau = trace M, s = sqrt(tau^2/4 - det M) (complex for zeta < 1: cos/sin).
    """
    tau = -2.0 * zeta * omega_n
    det = omega_n * omega_n
    s = cmath.sqrt(tau * tau / 4.0 - det)
    if abs(s) * h < 1e-8:  # critically damped limit: sinh(sh)/s -> h
        c, sh_over_s = 1.0, h
    else:
        c = cmath.cosh(s * h).real
        sh_over_s = (cmath.sinh(s * h) / s).real
    g = math.exp(tau * h / 2.0)
    a = c - tau / 2.0 * sh_over_s
    # M = [[0, 1], [-det, tau]]
    return (g * a, g * sh_over_s, -g * sh_over_s * det, g * (a + sh_over_s * tau))


@kernel
def substep_count(dt: float, max_substep: float, stiffness: float, factor: float, max_count: int = 100000) -> int:
    """Equal sub-steps so that h <= max_substep and h * stiffness <= factor."""
    n = math.ceil(dt / max_substep - 1e-9)
    m = math.ceil(dt * stiffness / factor - 1e-9) if stiffness > 0.0 else 1
    # max(1, min(max_count, max(n, m))) without the three calls (once per step of every model)
    if m > n:
        n = m
    if n > max_count:
        n = max_count
    return n if n > 1 else 1


def rk4_step(f: Callable[[float, Sequence[float]], Sequence[float]], t: float, y: Sequence[float],
             h: float) -> list[float]:
    """One classical RK4 step of y' = f(t, y)."""
    k1 = f(t, y)
    k2 = f(t + h / 2, [yi + h / 2 * ki for yi, ki in zip(y, k1)])
    k3 = f(t + h / 2, [yi + h / 2 * ki for yi, ki in zip(y, k2)])
    k4 = f(t + h, [yi + h * ki for yi, ki in zip(y, k3)])
    return [yi + h / 6 * (a + 2 * b + 2 * c + d) for yi, a, b, c, d in zip(y, k1, k2, k3, k4)]


@kernel
def end_stop(x: float, v: float, low: float, high: float) -> tuple[float, float]:
    """An inelastic end stop, as an exact clamp: ``x`` held within [low, high], and a velocity into the stop zeroed."""
    if x > high:
        x = high
        if v > 0.0:
            v = 0.0
    elif x < low:
        x = low
        if v < 0.0:
            v = 0.0
    return x, v


@kernel
def within(p: float, low: float, high: float) -> tuple[float, int]:
    """``p`` clamped to [low, high], and 1 where it was outside (0 where not, NaN included)."""
    if p < low:
        return low, 1
    if p > high:
        return high, 1
    return p, 0
