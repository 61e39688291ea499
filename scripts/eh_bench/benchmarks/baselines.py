"""Bare rclpy baselines for ``eh-bench benchmark``: what ROS 2 in Python does on
this machine with nothing of the bench in it.

    python -m eh_bench.benchmarks.baselines timer SECONDS [PRIORITY]
                                                             a node with a 1 kHz timer; at SCHED_FIFO
                                                             PRIORITY (set before rclpy starts, so that
                                                             every thread inherits it) if given
    python -m eh_bench.benchmarks.baselines pong             echoes std_msgs/UInt64 back
    python -m eh_bench.benchmarks.baselines ping SECONDS     round trips against pong
    python -m eh_bench.benchmarks.baselines echo PRIORITY    echoes raw bytes back, the bench's way
    python -m eh_bench.benchmarks.baselines paced SECONDS PRIORITY
                                                             one round trip per 1 ms against echo

Each prints one JSON object on its last line. ``timer``, ``ping`` and ``pong`` use
plain ``rclpy.spin``-style executors (the SingleThreadedExecutor), as a newcomer's
first node would. ``paced`` and ``echo`` move bytes the way the bench's plant and
controller do, with none of the bench's own work: the plant's 1 ms schedule (take
messages until just before the deadline, sleep to it, publish), serialized bytes
published and taken as they are, rclpy's EventsExecutor, the bench's Fast DDS
profile, and SCHED_FIFO PRIORITY (``paced``) and PRIORITY - 1 (``echo``) set before
rclpy starts. Their round trip is what the middleware alone costs the bench's
command latency.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from eh_msgs_util.environment import keep_discovery_local


def _percentiles_us(values) -> dict:
    values = np.asarray(values)
    if values.size == 0:
        return {"p50_us": None, "p99_us": None, "max_us": None}
    p50, p99 = np.percentile(values, [50, 99])
    return {"p50_us": float(p50 * 1e6), "p99_us": float(p99 * 1e6), "max_us": float(values.max() * 1e6)}


def _fifo(priority: int) -> str:
    """SCHED_FIFO ``priority`` for this process (0: none), before rclpy starts its threads; the policy got."""
    import os

    if not priority:
        return "SCHED_OTHER"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return f"SCHED_OTHER (SCHED_FIFO refused: {exc.strerror})"
    return f"SCHED_FIFO {priority}"


def timer(seconds: float, priority: int = 0) -> dict:
    policy = _fifo(priority)
    import rclpy

    rclpy.init()
    node = rclpy.create_node("baseline_timer")
    stamps: list[int] = []
    node.create_timer(1e-3, lambda: stamps.append(time.monotonic_ns()))
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.shutdown()
    wall = (np.asarray(stamps) - stamps[0]) * 1e-9
    periods = np.diff(wall)
    return {
        "scheduling": policy,
        "ticks": len(stamps),
        "achieved_rate_hz": float((len(stamps) - 1) / wall[-1]),
        "period_error": _percentiles_us(np.abs(periods - 1e-3)),
    }


def pong() -> None:
    import rclpy
    from std_msgs.msg import UInt64

    from eh_msgs_util.qos import SIGNAL_QOS

    rclpy.init()
    node = rclpy.create_node("baseline_pong")
    publisher = node.create_publisher(UInt64, "baseline/pong", SIGNAL_QOS)
    node.create_subscription(UInt64, "baseline/ping", publisher.publish, SIGNAL_QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, Exception):
        pass
    finally:
        if rclpy.ok():
            rclpy.shutdown()


def ping(seconds: float) -> dict:
    import rclpy
    from std_msgs.msg import UInt64

    from eh_msgs_util.qos import SIGNAL_QOS

    rclpy.init()
    node = rclpy.create_node("baseline_ping")
    publisher = node.create_publisher(UInt64, "baseline/ping", SIGNAL_QOS)
    sent: dict[int, int] = {}
    rtts: list[float] = []
    state = {"next": 0}

    def send():
        n = state["next"]
        state["next"] = n + 1
        sent[n] = time.monotonic_ns()
        publisher.publish(UInt64(data=n))

    def on_pong(msg):
        start = sent.pop(msg.data, None)
        if start is not None:
            rtts.append((time.monotonic_ns() - start) * 1e-9)
            send()

    node.create_subscription(UInt64, "baseline/pong", on_pong, SIGNAL_QOS)
    deadline = time.monotonic() + 30
    while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)
    started = time.monotonic()
    send()
    while time.monotonic() - started < seconds:
        rclpy.spin_once(node, timeout_sec=0.1)
    elapsed = time.monotonic() - started
    node.destroy_node()
    rclpy.shutdown()
    return {
        "round_trips": len(rtts),
        "round_trips_per_s": len(rtts) / elapsed,
        "latency": _percentiles_us(rtts),
    }


#: One period of the paced round trip, as the bench's tick.
PERIOD_NS = 1_000_000
#: The paced sender stops taking messages this long before a deadline (what an
#: EventsExecutor.spin_once may overrun its timeout by; the plant node's margin too).
SPIN_MARGIN_NS = 100_000
#: std_msgs/UInt64 as CDR: the little-endian encapsulation header, then the value.
CDR_HEADER = b"\x00\x01\x00\x00"


def _the_bench_way(priority: int) -> str:
    """The bench's Fast DDS profile and SCHED_FIFO ``priority`` (before rclpy starts); the policy got."""
    from eh_msgs_util.dds_profile import use_bench_profile

    use_bench_profile()
    return _fifo(priority)


def echo(priority: int) -> None:
    _the_bench_way(priority)
    import rclpy
    from std_msgs.msg import UInt64

    from eh_msgs_util.node_runtime import IDLE_SPIN_TIMEOUT_S, make_executor, spin
    from eh_msgs_util.realtime import FifoGuard
    from eh_msgs_util.qos import SIGNAL_QOS

    rclpy.init()
    node = rclpy.create_node("baseline_echo")
    publisher = node.create_publisher(UInt64, "baseline/answer", SIGNAL_QOS)
    node.create_subscription(UInt64, "baseline/ask", publisher.publish, SIGNAL_QOS, raw=True)
    executor = make_executor()
    executor.add_node(node)
    guard = FifoGuard()  # a FIFO loop never spins without a bound (Jazzy's EventsExecutor.spin does)
    try:
        while rclpy.ok():
            spin(executor, IDLE_SPIN_TIMEOUT_S)
            guard.check()
    except (KeyboardInterrupt, Exception):
        pass
    finally:
        if rclpy.ok():
            rclpy.shutdown()


def paced(seconds: float, priority: int) -> dict:
    """A round trip a period for ``seconds``: latency, and how many answers came after the next deadline."""
    policy = _the_bench_way(priority)
    import rclpy
    from std_msgs.msg import UInt64

    from eh_msgs_util.node_runtime import make_executor
    from eh_msgs_util.qos import SIGNAL_QOS
    from eh_msgs_util.realtime import FifoGuard

    rclpy.init()
    node = rclpy.create_node("baseline_paced")
    publisher = node.create_publisher(UInt64, "baseline/ask", SIGNAL_QOS)
    answered: dict[int, int] = {}

    def on_answer(data: bytes) -> None:
        answered.setdefault(int.from_bytes(data[4:12], "little"), time.monotonic_ns())

    node.create_subscription(UInt64, "baseline/answer", on_answer, SIGNAL_QOS, raw=True)
    executor = make_executor()
    executor.add_node(node)
    deadline_s = time.monotonic() + 30
    while (publisher.get_subscription_count() < 1 or node.count_publishers("baseline/answer") < 1) \
            and time.monotonic() < deadline_s:
        executor.spin_once(timeout_sec=0.05)
    settle_until = time.monotonic() + 0.5
    while time.monotonic() < settle_until:
        executor.spin_once(timeout_sec=0.05)
    ticks = int(seconds * 1e9 // PERIOD_NS)
    sent = [0] * ticks
    missed = 0
    start_ns = time.monotonic_ns() + PERIOD_NS
    guard = FifoGuard()
    for k in range(ticks):
        guard.check()
        deadline = start_ns + k * PERIOD_NS
        while (wait_ns := deadline - time.monotonic_ns() - SPIN_MARGIN_NS) > 0:
            executor.spin_once(timeout_sec=wait_ns * 1e-9)
        now = time.monotonic_ns()
        if now < deadline:
            time.sleep((deadline - now) * 1e-9)
        elif now - deadline >= PERIOD_NS:
            missed += 1
        sent[k] = time.monotonic_ns()
        publisher.publish(CDR_HEADER + k.to_bytes(8, "little"))
    drain_until = time.monotonic() + 0.2
    while time.monotonic() < drain_until:
        executor.spin_once(timeout_sec=0.02)
    node.destroy_node()
    rclpy.shutdown()
    rtts = [(answered[k] - sent[k]) * 1e-9 for k in range(ticks) if k in answered]
    late = sum(1 for k in range(ticks) if k not in answered or answered[k] > start_ns + (k + 1) * PERIOD_NS)
    return {
        "scheduling": policy,
        "round_trips": ticks,
        "answered": len(rtts),
        "latency": _percentiles_us(rtts),
        "late_share": late / ticks if ticks else None,
        "missed_share": missed / ticks if ticks else None,
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    keep_discovery_local()
    what = argv[0] if argv else ""
    if what == "timer":
        print(json.dumps(timer(float(argv[1]), int(argv[2]) if len(argv) > 2 else 0)))
    elif what == "ping":
        print(json.dumps(ping(float(argv[1]))))
    elif what == "pong":
        pong()
    elif what == "paced":
        print(json.dumps(paced(float(argv[1]), int(argv[2]))))
    elif what == "echo":
        echo(int(argv[1]))
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
