"""Sensor pieces shared by the plant models: quantisation and A/D conversion.

Plain-float functions (no numpy) because they run once per channel per 1 ms tick.
The noise itself is drawn by the model from its own seeded ``numpy.random.Generator``
so that one seed reproduces a whole run.
"""

from __future__ import annotations

import math

__all__ = ["quantise", "adc_step", "adc_scale", "adc_convert"]


def quantise(value: float, step: float) -> float:
    """Round ``value`` to the nearest multiple of ``step`` (mid-tread); ``step <= 0``: unchanged."""
    if step <= 0.0:
        return value
    return math.floor(value / step + 0.5) * step


def adc_step(full_scale: float, bits: int) -> float:
    """LSB of a unipolar ``bits``-bit converter spanning [0, full_scale): full_scale / 2**bits."""
    return full_scale / (1 << bits) if bits > 0 else 0.0


def adc_scale(full_scale: float, bits: int) -> tuple[float, int]:
    """(LSB, top code) of :func:`adc_convert`'s converter; (0.0, 0) for the ideal one (``bits <= 0``).

    A model that converts every tick keeps these and writes the conversion inline:
    ``code = floor(value / lsb + 0.5)`` clipped to [0, top], times ``lsb``.
    """
    if bits <= 0:
        return 0.0, 0
    return full_scale / (1 << bits), (1 << bits) - 1


def adc_convert(value: float, full_scale: float, bits: int) -> float:
    """Unipolar A/D conversion: code = round(value / LSB) clipped to [0, 2**bits - 1].

    Returns the code times the LSB (the value the computer sees). ``bits == 0``: ideal
    converter (value unchanged, no clipping). Values below 0 read as 0 and values at or
    above full scale read as the top code (saturated transducer / converter).
    """
    if bits <= 0:
        return value
    lsb, top = adc_scale(full_scale, bits)
    code = math.floor(value / lsb + 0.5)
    if code < 0:
        code = 0
    elif code > top:
        code = top
    return code * lsb
