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

"""Seal friction with stiction and a Stribeck curve: the LuGre model.

Canudas de Wit, Olsson, Astrom and Lischinsky, "A new model for control of
systems with friction", IEEE Trans. Automatic Control 40(3):419-425, 1995,
eqs (2)-(4). The contact is an average bristle of deflection z::

    g(v)   = F_c + (F_s - F_c) exp(-(v/v_s)^2)        Stribeck curve, F_c <= g <= F_s
    dz/dt  = v - sigma0 |v| z / g(v)
    F      = sigma0 z + sigma1 dz/dt + sigma2 v

At constant velocity z settles at g(v) sign(v) / sigma0 and the force at the
static map g(v) sign(v) + sigma2 v: breakaway at F_s, falling to F_c beyond v_s
(the Stribeck effect), viscous above. Below breakaway the seal does not slide: it
deflects elastically (pre-sliding, stiffness sigma0), so a piston held by an
integrator sticks, then jumps when the force passes F_s. That stick-slip is what
makes an integrating position loop hunt on a real rig, and what a smoothed
Coulomb term (tanh) cannot do: a tanh creeps at any force.

The functions are kernels (``eh_msgs_util.jit``): each plant's right-hand side calls
them at every RK4 stage. ``g`` needs F_c > 0; with ``static_n <= 0`` there is no
dry friction and the force is viscous only (z stays 0).
"""

from __future__ import annotations

import math

from eh_msgs_util.jit import kernel

__all__ = ["lugre", "lugre_static_force", "lugre_rate", "check_lugre_parameters"]


def check_lugre_parameters(coulomb_n: float, static_n: float) -> None:
    """Raise a ValueError unless F_c <= F_s and, with dry friction (F_s > 0), F_c > 0.

    For a plant's ``__post_init__``, whose fields are ``coulomb_friction_n`` and
    ``static_friction_n``: breakaway is at least the sliding friction, and ``g``,
    which the bristle law divides by, is at least F_c.
    """
    if not static_n >= coulomb_n:
        raise ValueError(
            f"parameter 'static_friction_n' = {static_n!r} out of range: must be >= "
            f"coulomb_friction_n = {coulomb_n!r} (breakaway is at least the sliding friction)"
        )
    if static_n > 0.0 and not coulomb_n > 0.0:
        raise ValueError(
            f"parameter 'coulomb_friction_n' = {coulomb_n!r} out of range: must be > 0 when "
            f"static_friction_n = {static_n!r} > 0 (the LuGre bristle law divides by "
            f"g(v) >= F_c; set both to 0 for no dry friction)"
        )


@kernel
def lugre(v: float, z: float, coulomb_n: float, static_n: float, stribeck_m_s: float,
          sigma0_n_m: float, sigma1_n_s_m: float, sigma2_n_s_m: float) -> tuple[float, float]:
    """(friction force F, dz/dt) at velocity ``v`` and bristle deflection ``z``; F opposes v > 0."""
    if static_n <= 0.0:
        return sigma2_n_s_m * v, 0.0
    r = v / stribeck_m_s
    g = coulomb_n + (static_n - coulomb_n) * math.exp(-r * r)
    dz = v - sigma0_n_m * abs(v) * z / g
    return sigma0_n_m * z + sigma1_n_s_m * dz + sigma2_n_s_m * v, dz


@kernel
def lugre_static_force(v: float, coulomb_n: float, static_n: float, stribeck_m_s: float,
                       sigma2_n_s_m: float) -> float:
    """The steady-sliding force at velocity ``v`` (dz/dt = 0): the Stribeck curve plus viscous."""
    if static_n <= 0.0 or v == 0.0:
        return sigma2_n_s_m * v
    r = v / stribeck_m_s
    g = coulomb_n + (static_n - coulomb_n) * math.exp(-r * r)
    return (g if v > 0.0 else -g) + sigma2_n_s_m * v


@kernel
def lugre_rate(v: float, coulomb_n: float, static_n: float, stribeck_m_s: float, sigma0_n_m: float,
               sigma1_n_s_m: float, sigma2_n_s_m: float, inv_mass_kg: float) -> float:
    """An upper estimate (1/s) of the fastest eigenvalue the friction adds at velocity ``v``.

    The bristle's own relaxation sigma0 |v| / g(v) (largest where g is smallest,
    so F_c is used), its pre-sliding oscillation sqrt(sigma0 / m) and the
    damping (sigma1 + sigma2) / m, summed: each RK4 sub-step h must keep
    h * rate within the method's stability region.
    """
    damping = (sigma1_n_s_m + sigma2_n_s_m) * inv_mass_kg
    if static_n <= 0.0:
        return damping
    return sigma0_n_m * abs(v) / coulomb_n + math.sqrt(sigma0_n_m * inv_mass_kg) + damping
