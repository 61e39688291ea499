"""``eh-bench benchmark``: the bench's speed and timing beside bare-rclpy baselines, in one run.

Every row runs at each load of ``--load`` (default 0 and 2): that many normal-priority
busy processes (:func:`busy_load`) run beside it, so loaded figures can be compared
between runs and machines. Rows:

0. the machine itself: how often a busy loop loses its CPU, and the share of the
   CPUs' time the hypervisor gave elsewhere (``steal`` in ``/proc/stat``) over each
   load's rows; each real-time row also says its own share;
1. a bare rclpy node with a 1 kHz timer, at default priority and at SCHED_FIFO 50
   (set before rclpy starts, so that every thread inherits it): rate, period error;
2. a bare rclpy ping-pong between two processes: round trips/s, latency (the floor
   for lockstep); and a round trip a millisecond the bench's way (its schedule, raw
   bytes, EventsExecutor, its Fast DDS profile, FIFO 50/49 where permitted), with none
   of the bench's work: latency, late answers (what the middleware alone costs row 3);
3. the bench in real time, in every combination of scheduling (default, SCHED_FIFO
   50/49 where permitted) and layout (plant, controller and recorder as 3 processes;
   plant and controller composed in one): rate, period error, latency, late commands,
   missed ticks; then at FIFO three variants of the 3 processes: only the loop's threads
   raised (``realtime_scope: loop``), ``overrun_policy: skip``, and the live view
   serving beside the loop (``--live``, no client connected). The targets
   (:data:`TARGETS`, for FIFO at load 2) are marked met or missed on each such row;
4. the bench in lockstep: simulated seconds per wall second;
5. each bench's plant with its scenario's controller in-process: simulated seconds
   per wall second, the fastest of three runs after a short warm-up run.

Every figure is measured in this run; the table is also written as JSON so runs on
different days or machines can be compared.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from ..bench.domains import claim_domain


def _baseline(args: list[str], domain_id: int, timeout_s: float) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    out = subprocess.run([sys.executable, "-m", "eh_bench.benchmarks.baselines", *args], env=env,
                         capture_output=True, text=True, timeout=timeout_s, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def cpu_stalls(seconds: float = 3.0, threshold_s: float = 0.002) -> dict:
    """How often a busy pure-Python loop loses its CPU for longer than ``threshold_s``.

    No ROS at all: on a shared VM the host preempts busy vCPUs, and nothing a
    1 kHz loop does can beat that. This row says how noisy the machine is.
    """
    start = last = time.monotonic_ns()
    end = start + int(seconds * 1e9)
    stalls: list[float] = []
    while last < end:
        now = time.monotonic_ns()
        if now - last > threshold_s * 1e9:
            stalls.append((now - last) * 1e-9)
        last = now
    return {
        "seconds": seconds,
        "threshold_ms": threshold_s * 1e3,
        "stalls_per_s": len(stalls) / seconds,
        "stall_max_ms": max(stalls) * 1e3 if stalls else 0.0,
        "stalled_share": sum(stalls) / seconds,
    }


def cpu_times() -> tuple[int, int] | None:
    """(stolen, total) CPU time of all CPUs since boot, in ticks; None where /proc/stat has no steal field."""
    try:
        with open("/proc/stat") as stat:
            fields = stat.readline().split()
    except OSError:
        return None
    if len(fields) < 9 or fields[0] != "cpu":
        return None
    ticks = [int(value) for value in fields[1:9]]  # user nice system idle iowait irq softirq steal
    return ticks[7], sum(ticks)


def stolen_share(before: tuple[int, int] | None, after: tuple[int, int] | None) -> float | None:
    """The share of the CPUs' time between two :func:`cpu_times` that a virtual machine's host took."""
    if before is None or after is None or after[1] <= before[1]:
        return None
    return (after[0] - before[0]) / (after[1] - before[1])


def bare_timer(seconds: float, priority: int = 0) -> dict:
    with claim_domain() as domain:
        return _baseline(["timer", str(seconds), str(priority)], domain.domain_id, seconds + 60)


def _against_a_partner(partner: list[str], args: list[str], timeout_s: float) -> dict:
    """A baseline that needs a second process answering it (``partner``), both in a domain of their own."""
    with claim_domain() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain.domain_id))
        answering = subprocess.Popen([sys.executable, "-m", "eh_bench.benchmarks.baselines", *partner], env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     preexec_fn=_die_with_parent())
        try:
            return _baseline(args, domain.domain_id, timeout_s)
        finally:
            answering.send_signal(signal.SIGINT)
            try:
                answering.wait(10)
            except subprocess.TimeoutExpired:
                answering.kill()


def bare_ping_pong(seconds: float) -> dict:
    return _against_a_partner(["pong"], ["ping", str(seconds)], seconds + 60)


#: The paced round trip's priorities: the plant's, and one below for the controller's side.
PACED_PRIORITY = 50


def paced_round_trip(seconds: float) -> dict:
    return _against_a_partner(["echo", str(PACED_PRIORITY - 1)], ["paced", str(seconds), str(PACED_PRIORITY)],
                              seconds + 60)


def bench_run(scenario_name: str, mode: str, seconds: float, work: Path, realtime=None,
              compose: bool = False, live: bool = False, live_node: bool = False) -> dict:
    """One run's timing block; ``live``: served by the recorder, ``live_node``: by the live node beside it."""
    from ..bench.runner import LiveView, run_bench
    from ..bench.scenarios import load_scenario

    scenario = load_scenario(scenario_name)
    work.mkdir(parents=True, exist_ok=True)
    out = Path(tempfile.mkdtemp(prefix=f"{scenario_name}-{mode}-", dir=work)) / "run"
    result = run_bench(scenario, scenario.default_controller, out, duration_s=seconds, mode=mode,
                       progress=lambda _t: None, realtime=realtime, compose=compose,
                       live=LiveView(port=0, own_process=live_node) if live or live_node else None)
    timing = result.metrics.get("timing") or {}
    timing["recording_complete"] = result.metrics.get("recording_complete")
    timing["degraded"] = result.metrics.get("degraded")
    return timing


#: Load processes are ended after this long whatever happens (a benchmark that died, say).
LOAD_LIMIT_S = 3600.0
BUSY_LOOP = ("import time\nend = time.monotonic() + {limit}\n"
             "while time.monotonic() < end:\n    pass\n")


def _die_with_parent():
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    return lambda: prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG


@contextlib.contextmanager
def busy_load(processes: int, cpus: set[int] | None = None):
    """``processes`` normal-priority busy Python loops, running while the block runs (on ``cpus``, if given).

    Each ends by itself after ``LOAD_LIMIT_S`` and with this process (PR_SET_PDEATHSIG),
    and is killed when the block ends.
    """
    busy = [subprocess.Popen([sys.executable, "-c", BUSY_LOOP.format(limit=LOAD_LIMIT_S)],
                             stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True, preexec_fn=_die_with_parent())
            for _ in range(processes)]
    try:
        for process in busy:
            if cpus:
                os.sched_setaffinity(process.pid, cpus)
        if busy:
            time.sleep(0.5)  # running before the row starts
        yield busy
    finally:
        for process in busy:
            process.kill()
        for process in busy:
            process.wait()


#: The targets of a real-time run at SCHED_FIFO on a 2-core machine at load 2 (benchmark figures).
TARGETS = (
    ("period error p99", ("period_error", "p99_us"), 100.0, "µs"),
    ("latency p50", ("latency", "p50_us"), 200.0, "µs"),
    ("latency p99", ("latency", "p99_us"), 500.0, "µs"),
    ("late", ("late_share",), 0.002, "%"),
    ("missed", ("missed_share",), 0.0005, "%"),
)
TARGET_LOAD = 2


def _figure(block: dict, path: tuple[str, ...]) -> Any:
    value: Any = block  # a JSON value: a nested block, a number or None
    for key in path:
        value = (value or {}).get(key)
    return value


def check_targets(timing: dict) -> dict:
    """``{"met": bool, "missed": [names]}`` of :data:`TARGETS` for one real-time row."""
    missed = []
    for name, path, bound, _unit in TARGETS:
        value = _figure(timing, path)
        if value is None or not value <= bound:
            missed.append(name)
    return {"met": not missed, "missed": missed}


def realtime_rows():
    """The real-time bench rows: (label, ``RealtimeOptions``, compose, live view)."""
    from ..bench.runner import RealtimeOptions

    default, fifo = RealtimeOptions(priority=0), RealtimeOptions()
    return [
        ("default priority, 3 processes", default, False, False),
        ("default priority, composed", default, True, False),
        ("FIFO, 3 processes", fifo, False, False),
        ("FIFO, composed", fifo, True, False),
        ("FIFO, 3 processes, loop threads only", RealtimeOptions(scope="loop"), False, False),
        ("FIFO, 3 processes, overrun skip", RealtimeOptions(overrun_policy="skip"), False, False),
        # What serving the run costs the loop; against the "FIFO, 3 processes" row.
        ("FIFO, 3 processes, live view serving", fifo, False, True),
    ]


#: Timed in-process runs per bench; the row is the fastest.
IN_PROCESS_REPEATS = 3


def in_process(seconds: float) -> list[dict]:
    from ..bench.inprocess import simulate
    from ..bench.scenarios import load_scenario, scenario_names

    rows, seen = [], set()
    for name in scenario_names():
        scenario = load_scenario(name)
        if scenario.bench in seen:
            continue
        seen.add(scenario.bench)
        # The first run of a process also loads the compiled kernels and the scenario's
        # files: a short one first, so that the figure is the loop's; then the best of
        # IN_PROCESS_REPEATS, since on a shared machine the others measure its neighbours.
        simulate(scenario, scenario.default_controller, duration_s=min(seconds, 0.5))
        walls = []
        for _ in range(IN_PROCESS_REPEATS):
            started = time.perf_counter()
            simulate(scenario, scenario.default_controller, duration_s=seconds)
            walls.append(time.perf_counter() - started)
        wall = min(walls)
        rows.append({"bench": scenario.bench, "scenario": name, "controller": scenario.default_controller,
                     "simulated_s": seconds, "wall_s": wall, "realtime_factor": seconds / wall,
                     "repeats": IN_PROCESS_REPEATS})
    return rows


def dds_settings() -> str:
    """Which Fast DDS settings the bench's nodes start with here (``eh_msgs_util.dds_profile``);
    the bare baselines always run with the middleware's defaults."""
    from eh_msgs_util.dds_profile import PROFILE_VARIABLES, SWITCH_VARIABLE, uses_fast_dds

    if not uses_fast_dds():
        return f"{os.environ['RMW_IMPLEMENTATION']} (no bench profile)"
    for name in PROFILE_VARIABLES:
        if os.environ.get(name):
            return f"Fast DDS, the user's profile ({name})"
    if os.environ.get(SWITCH_VARIABLE, "1").strip() == "0":
        return f"Fast DDS defaults ({SWITCH_VARIABLE}=0)"
    return "Fast DDS, the bench profile"


def _us(block: dict | None, key: str) -> str:
    value = (block or {}).get(key)
    return "—" if value is None else f"{value:.0f}"


def _share(value) -> str:
    return "—" if value is None else f"{100 * value:.2f}"


def format_table(results: dict) -> str:
    """The figures as a Markdown table: one line per row and load, the loads of a row side by side."""
    loads = results["loads"]
    lines = ["| row | load | figures |", "|---|---|---|"]
    for load in loads:
        c = results["by_load"][str(load)]["cpu_stalls"]
        steal = results["by_load"][str(load)].get("host_steal_share")
        lines.append(f"| 0. the machine: a busy loop, no ROS | {load} | {c['stalls_per_s']:.0f} stalls > "
                     f"{c['threshold_ms']:g} ms per s, longest {c['stall_max_ms']:.1f} ms; the host took "
                     f"{_share(steal)} % of the CPUs' time over this load's rows |")
    for label, key in (("default priority", "bare_timer"), ("SCHED_FIFO 50", "bare_timer_fifo")):
        for load in loads:
            t = results["by_load"][str(load)][key]
            lines.append(f"| 1. bare rclpy 1 kHz timer, {label} | {load} | {t['achieved_rate_hz']:.1f} Hz, "
                         f"period error p99 {_us(t['period_error'], 'p99_us')} µs ({t.get('scheduling')}) |")
    for load in loads:
        p = results["by_load"][str(load)]["bare_ping_pong"]
        lines.append(f"| 2. bare rclpy ping-pong, 2 processes | {load} | {p['round_trips_per_s']:.0f} round trips/s, "
                     f"latency p50 {_us(p['latency'], 'p50_us')} µs, p99 {_us(p['latency'], 'p99_us')} µs |")
    for load in loads:
        p = results["by_load"][str(load)].get("paced_round_trip")
        if p:
            lines.append(f"| 2. round trip a ms the bench's way, no bench work ({p.get('scheduling')}) | {load} | "
                         f"latency p50 {_us(p['latency'], 'p50_us')} µs, p99 {_us(p['latency'], 'p99_us')} µs; "
                         f"late {_share(p.get('late_share'))} %, missed {_share(p.get('missed_share'))} % |")
    lines += ["", f"3. the bench in real time ({results['scenario']}, {results['seconds']:g} s a row; "
              f"targets for FIFO at load {TARGET_LOAD}: "
              + ", ".join(f"{name} <= {bound * 100:g} %" if unit == "%" else f"{name} <= {bound:g} {unit}"
                          for name, _path, bound, unit in TARGETS) + ")", "",
              "| scheduling, layout | load | rate Hz | period error p99 µs | latency p50 µs | latency p99 µs | "
              "late % | missed % | host steal % | targets |", "|---|---|---|---|---|---|---|---|---|---|"]
    for label, *_rest in realtime_rows():
        for load in loads:
            r = results["by_load"][str(load)]["realtime"].get(label)
            if r is None:
                continue
            if r.get("error"):
                lines.append(f"| {label} | {load} | failed: {r['error'][:80]} | | | | | | | |")
                continue
            mark = r.get("targets") or {}
            verdict = "met" if mark.get("met") else "missed: " + ", ".join(mark.get("missed") or [])
            got = r.get("got") or ""
            lines.append(
                f"| {label}{f' ({got})' if got else ''} | {load} | {r.get('achieved_rate_hz') or float('nan'):.1f} | "
                f"{_us(r.get('period_error'), 'p99_us')} | {_us(r.get('latency'), 'p50_us')} | "
                f"{_us(r.get('latency'), 'p99_us')} | {_share(r.get('late_share'))} | "
                f"{_share(r.get('missed_share'))} | {_share(r.get('host_steal_share'))} | {verdict} |")
    lines += ["", "| row | load | figures |", "|---|---|---|"]
    for load in loads:
        lock = results["by_load"][str(load)]["bench_lockstep"]
        lines.append(f"| 4. bench, lockstep ({results['scenario']}) | {load} | "
                     f"{lock.get('realtime_factor') or float('nan'):.2f} simulated s per wall s |")
    for load in loads:
        for row in results["by_load"][str(load)]["in_process"]:
            lines.append(f"| 5. in-process {row['bench']} + {row['controller']} | {load} | "
                         f"{row['realtime_factor']:.1f} simulated s per wall s |")
    lines.append("")
    lines.append(f"(load N: N normal-priority busy processes beside the row; {results.get('dds', 'Fast DDS')}; "
                 f"{results['cores']} cores, load average before: {results['load_average_before']}; "
                 f"{results['wall_s']:.0f} s in all)")
    return "\n".join(lines)


def _scheduling_got(timing: dict) -> str:
    """What plant and controller actually got, in a few words ('' when they got what was asked)."""
    nodes = timing.get("scheduling") or {}
    refused = [name for name, info in nodes.items() if info and info.get("refused")]
    return f"refused for {', '.join(refused)}: normal priority" if refused else ""


def _realtime_row(scenario: str, seconds: float, work: Path, realtime, compose: bool, live: bool) -> dict:
    before = cpu_times()
    try:
        timing = bench_run(scenario, "realtime", seconds, work, realtime=realtime, compose=compose, live=live)
    except Exception as exc:  # one failed row (a run the machine made fail) does not end the benchmark
        return {"error": f"{type(exc).__name__}: {exc}"}
    timing["host_steal_share"] = stolen_share(before, cpu_times())
    timing["targets"] = check_targets(timing)
    timing["got"] = _scheduling_got(timing)
    return timing


def run_benchmark(seconds: float, scenario: str, json_path: Path | None, progress=print,
                  loads: tuple[int, ...] = (0, 2)) -> dict:
    """Every row at every load in ``loads``; the results (and the JSON at ``json_path``)."""
    started = time.monotonic()
    results: dict = {
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "python": platform.python_version(),
        "cores": os.cpu_count(),
        "load_average_before": [round(x, 2) for x in os.getloadavg()],
        "seconds": seconds,
        "scenario": scenario,
        "dds": dds_settings(),
        "loads": list(loads),
        "targets": {name: {"bound": bound, "unit": unit} for name, _p, bound, unit in TARGETS},
        "by_load": {},
    }
    rows = realtime_rows()
    steps = 7 + len(rows)
    with tempfile.TemporaryDirectory(prefix="eh-bench-benchmark-") as tmp:
        for load in loads:
            figures: dict = {"realtime": {}}
            results["by_load"][str(load)] = figures
            step = iter(range(1, steps + 1))
            load_started = cpu_times()
            with busy_load(load):
                progress(f"[load {load}, {next(step)}/{steps}] CPU stalls of a busy loop, 3 s")
                figures["cpu_stalls"] = cpu_stalls()
                progress(f"[load {load}, {next(step)}/{steps}] bare rclpy 1 kHz timer, {seconds:g} s")
                figures["bare_timer"] = bare_timer(seconds)
                progress(f"[load {load}, {next(step)}/{steps}] bare rclpy 1 kHz timer at SCHED_FIFO 50, {seconds:g} s")
                figures["bare_timer_fifo"] = bare_timer(seconds, 50)
                progress(f"[load {load}, {next(step)}/{steps}] bare rclpy ping-pong, {seconds:g} s")
                figures["bare_ping_pong"] = bare_ping_pong(seconds)
                progress(f"[load {load}, {next(step)}/{steps}] a round trip a ms the bench's way, {seconds:g} s")
                figures["paced_round_trip"] = paced_round_trip(seconds)
                for label, realtime, compose, live in rows:
                    progress(f"[load {load}, {next(step)}/{steps}] bench in real time, {label}, {seconds:g} s")
                    figures["realtime"][label] = _realtime_row(scenario, seconds, Path(tmp), realtime, compose, live)
                progress(f"[load {load}, {next(step)}/{steps}] bench in lockstep, {seconds:g} s simulated")
                figures["bench_lockstep"] = bench_run(scenario, "lockstep", seconds, Path(tmp))
                progress(f"[load {load}, {next(step)}/{steps}] plants with their controllers in-process")
                figures["in_process"] = in_process(min(seconds, 10.0))
            figures["host_steal_share"] = stolen_share(load_started, cpu_times())
    results["wall_s"] = time.monotonic() - started
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(results, indent=2, sort_keys=True))
    return results
