"""Loop timing of a run, from the plant's per-tick ``bench/timing`` record.

Computed offline from what the plant measured of itself: when each state was
published (achieved rate, period error), when the command answering it came
back (state -> command latency), which command was applied (late share) and how
long each tick's work took.

Two counts, apart:

* **missed** ticks: the loop came to the tick a whole period or more after its
  deadline (``overrun`` in the record; in a bag from before that field, a wake-up
  error of a period or more). Under ``overrun_policy: catch_up`` such a tick was
  sampled and published late; under ``skip`` it was not sampled at all (only its
  timing record exists). ``missed_share`` is over every tick after the first.
* **late** commands: a sampled tick whose applied command did not answer the tick
  before it (the controller's answer had not arrived by the deadline).
  ``late_share`` is over the sampled ticks after the first. Under ``catch_up`` a
  missed tick is late too; under ``skip`` it is not sampled, so not judged.
"""

from __future__ import annotations

import numpy as np

from .bagio import SignalTable


def _percentiles_us(values: np.ndarray) -> dict[str, float | None]:
    if values.size == 0:
        return {"p50_us": None, "p99_us": None, "max_us": None}
    p50, p99 = np.percentile(values, [50, 99])
    return {"p50_us": float(p50 * 1e6), "p99_us": float(p99 * 1e6), "max_us": float(values.max() * 1e6)}


OVERRUN_SKIPPED = 2  # eh_msgs_util.contract.OVERRUN_SKIPPED (this layer imports nothing that needs ROS)


def skipped_ticks(timing: SignalTable | None) -> np.ndarray:
    """The ticks the plant skipped (``overrun_policy: skip``): nothing but their timing was sent."""
    if timing is None or "overrun" not in timing.names or not len(timing):
        return np.zeros(0, dtype=np.int64)
    return np.unique(timing.ticks[timing.column("overrun") == OVERRUN_SKIPPED])


def loop_timing_metrics(timing: SignalTable | None, tick_period_s: float, clock_mode: str | None) -> dict | None:
    """The ``timing`` object of metrics.json, or None if the bag has no timing record."""
    if timing is None or len(timing) < 2:
        return None
    order = np.argsort(timing.ticks, kind="stable")
    ticks = timing.ticks[order]
    keep = np.concatenate(([True], np.diff(ticks) > 0))
    ticks = ticks[keep]
    wall = timing.column("wall_time_s")[order][keep]
    wake_error = timing.column("wake_error_s")[order][keep]
    execution = timing.column("execution_time_s")[order][keep]
    applied = timing.column("applied_command_tick")[order][keep]
    latency = timing.column("command_latency_s")[order][keep]
    realtime = clock_mode == "realtime"
    if "overrun" in timing.names:
        overrun = timing.column("overrun")[order][keep]
    else:  # recorded before the plant flagged its overruns: it always caught up
        overrun = (realtime & (wake_error >= tick_period_s * (1 - 1e-9))).astype(float)
    sampled = overrun != OVERRUN_SKIPPED
    judged = ticks > ticks[0]

    s_ticks, s_wall = ticks[sampled], wall[sampled]
    consecutive = np.diff(s_ticks) == 1
    periods = np.diff(s_wall)[consecutive]
    span = s_wall[-1] - s_wall[0] if s_wall.size else 0.0
    simulated = (ticks[-1] - ticks[0]) * tick_period_s
    # Each command's latency once: where the applied command changes.
    answered = np.isfinite(applied)
    first_use = sampled & answered & np.concatenate(([True], applied[1:] != applied[:-1]))
    latencies = latency[first_use & np.isfinite(latency)]
    late = judged & sampled & (~answered | (applied != ticks - 1))
    missed = judged & (overrun != 0)
    judged_sampled = int((judged & sampled).sum())
    return {
        "clock_mode": clock_mode,
        "ticks": int(ticks.size),
        "sampled_ticks": int(sampled.sum()),
        "wall_time_s": float(span),
        "achieved_rate_hz": float((ticks[-1] - ticks[0]) / span) if span > 0 else None,
        "realtime_factor": float(simulated / span) if span > 0 else None,
        "period_error": _percentiles_us(np.abs(periods - tick_period_s)),
        "wake_error": _percentiles_us(wake_error[judged & sampled]) if realtime else None,
        "latency": _percentiles_us(latencies),
        "execution_time": _percentiles_us(execution[sampled & np.isfinite(execution)]),
        "late_commands": int(late.sum()),
        "late_share": float(late.sum() / max(judged_sampled, 1)),
        "missed_ticks": int(missed.sum()),
        "missed_share": float(missed.sum() / max(int(judged.sum()), 1)),
        "skipped_ticks": int((~sampled).sum()),
    }
