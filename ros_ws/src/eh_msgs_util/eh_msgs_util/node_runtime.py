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

"""How every bench node process starts, spins and stops.

One place owns the process lifecycle so that all nodes behave alike: discovery
kept on this machine, the bench's Fast DDS profile (``eh_msgs_util.dds_profile``),
the shared-memory files of killed processes removed before the participant starts
(``eh_msgs_util.dds_shm``), SIGINT and SIGTERM end the spin loop cleanly (no Python traceback, the node's
``close()`` runs so a recorder finishes its bag), and the exit code says whether
the node finished its job.

A node that asks for real-time scheduling (``realtime_settings()``, see
``eh_msgs_util.realtime``) gets it once it is built and its executor exists, before
the first spin; a loop that then runs at SCHED_FIFO is bounded by a
``realtime.FifoGuard``. :func:`run_nodes` runs several nodes in one process on one
executor, as ROS 2 composition does (``eh_msgs_util.compose``).
"""

from __future__ import annotations

import dataclasses
import faulthandler
import gc
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import Protocol, TYPE_CHECKING

from .dds_profile import uses_fast_dds, use_bench_profile
from .dds_shm import remove_zombie_files
from .environment import keep_discovery_local

if TYPE_CHECKING:
    from .realtime import FifoGuard


class BenchNode(Protocol):
    """What ``run_node`` needs from a node object (an ``rclpy.node.Node``)."""

    def finished(self) -> bool: ...

    def exit_code(self) -> int: ...

    def close(self) -> None: ...

    def destroy_node(self) -> None: ...


class ParameterError(ValueError):
    """A node parameter is invalid; the message names it and what is allowed."""


IDLE_SPIN_TIMEOUT_S = 0.05
EXECUTOR_VARIABLE = "EH_BENCH_EXECUTOR"
EXECUTORS = ("events", "single_threaded")


def make_executor():
    """The executor: rclpy's EventsExecutor unless ``EH_BENCH_EXECUTOR=single_threaded``.

    Measured on the bench (``eh-bench benchmark``): the events executor needs well
    under half the CPU per message of the SingleThreadedExecutor, which at 1 kHz on
    five topics decides whether a lockstep run keeps up; idle, it sleeps as the
    other does. It is still marked experimental in rclpy, hence the way back.
    """
    import os

    choice = os.environ.get(EXECUTOR_VARIABLE, "events")
    if choice not in EXECUTORS:
        raise ParameterError(f"{EXECUTOR_VARIABLE}={choice!r}: expected one of {', '.join(EXECUTORS)}")
    if choice == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    from rclpy.executors import SingleThreadedExecutor

    return SingleThreadedExecutor()


def spin(executor, timeout_s: float) -> None:
    """Take callbacks for ``timeout_s``.

    A node that keeps its own schedule asks for less than ``IDLE_SPIN_TIMEOUT_S``
    and gets one callback at most (``spin_once``), so that it has the thread back
    in time. Otherwise the executor runs every callback that comes for the whole
    ``timeout_s`` without returning to this loop in between: at several thousand
    messages a second, a ``spin_once`` per message is measurably slower (the
    Jazzy EventsExecutor's ``spin`` takes no timeout, but waiting on a future that
    never completes is the same loop).
    """
    if timeout_s < IDLE_SPIN_TIMEOUT_S:
        executor.spin_once(timeout_sec=timeout_s)
    else:
        from rclpy.task import Future

        executor.spin_until_future_complete(Future(), timeout_sec=timeout_s)


#: Composed nodes: once one of them has finished, how long the others may take to finish too.
COMPOSED_FINISH_GRACE_S = 5.0
#: How long the middleware's teardown may take once every node has closed (a recorder's
#: bag is complete by then) before the process ends without it.
TEARDOWN_TIMEOUT_S = 10.0
#: How much later than that the process ends without the GIL, saying where it hung.
TEARDOWN_DUMP_AFTER_S = 5.0


def exit_if_teardown_hangs(exit_code: Callable[[], int], timeout_s: float = TEARDOWN_TIMEOUT_S) -> threading.Timer:
    """End the process with ``exit_code()`` if it is still running ``timeout_s`` from now, unless cancelled.

    Started once the nodes have closed, cancelled once rclpy has shut down: destroying them and shutting rclpy down
    deletes the DDS entities, which once in a while blocked a finished recorder for
    longer than its runner waits (its bag already closed and complete). A daemon timer,
    so a process that ends in time is not held up by it.
    """
    def give_up() -> None:
        print(f"[WARN] the middleware's teardown did not finish in {timeout_s:g} s; exiting without it",
              file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(exit_code())

    timer = _TeardownWatchdog(timeout_s, give_up)
    timer.daemon = True
    timer.start()
    # The timer needs the GIL; a teardown blocked in C while holding it keeps it from
    # running. faulthandler's watchdog is a C thread: a little later it writes every
    # thread's stack to the log (where the teardown hangs) and ends the process (code 1).
    faulthandler.dump_traceback_later(timeout_s + TEARDOWN_DUMP_AFTER_S, exit=True)
    return timer


class _TeardownWatchdog(threading.Timer):
    def cancel(self) -> None:
        """Neither watchdog fires: the teardown has finished."""
        super().cancel()
        faulthandler.cancel_dump_traceback_later()


def run_node(make_node: Callable[[], BenchNode], argv: list[str] | None = None) -> int:
    return run_nodes([make_node], argv)


def apply_node_realtime(nodes: list) -> FifoGuard | None:
    """Real-time scheduling for the process of ``nodes``; the FifoGuard of its loop, or None.

    The nodes share the process's threads, so the request with the highest priority
    decides (its scope and CPUs; memory is locked if any node asks). Each node is told
    what the process got (``realtime_applied(record, guard)``).
    """
    from .realtime import FifoGuard, apply_realtime

    requests = [(node, node.realtime_settings()) for node in nodes if hasattr(node, "realtime_settings")]
    requests = [(node, settings) for node, settings in requests if settings is not None]
    if not requests:
        return None
    leader, chosen = max(requests, key=lambda request: request[1].realtime_priority)
    chosen = dataclasses.replace(chosen, lock_memory=any(s.lock_memory for _n, s in requests))
    names = [node.get_name() for node, _s in requests]
    logger = leader.get_logger()
    record = apply_realtime(chosen, log=logger.info, warn=logger.warning,
                            who=" and ".join(names) + (" (one process)" if len(names) > 1 else ""))
    guard = FifoGuard() if record["policy"] in ("SCHED_FIFO", "SCHED_RR") else None
    for node, _settings in requests:
        if hasattr(node, "realtime_applied"):
            node.realtime_applied(dict(record, nodes=names), guard)
    return guard


def run_nodes(factories: list[Callable[[], BenchNode]], argv: list[str] | None = None) -> int:
    """Build the nodes, spin them on one executor until they have finished, close them; the exit code.

    The exit code is the first non-zero one among the nodes' (0 when stopped by a signal).
    """
    keep_discovery_local()
    use_bench_profile()
    if uses_fast_dds():
        # A killed process's port can hold a lock that makes this participant wait for ever.
        removed = remove_zombie_files()
        if removed:
            print(removed.describe(), file=sys.stderr, flush=True)
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    argv = sys.argv if argv is None else argv
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop_requested: list[int] = []

    def request_stop(signum, _frame):
        stop_requested.append(signum)

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    nodes: list = []
    code = 1  # what an exception ends with; the loop's end sets the real one
    try:
        try:
            for make_node in factories:
                nodes.append(make_node())
            executor = make_executor()
        except ParameterError as exc:
            print(f"error: {exc}", file=sys.stderr, flush=True)
            code = 2
            return code
        for node in nodes:
            executor.add_node(node)
        guard = apply_node_realtime(nodes)
        # Everything built so far (rclpy, numpy, the model) lives for the whole run:
        # move it out of the collector's sight, so that a full collection in the
        # middle of a 1 kHz run walks only the run's own objects (tens of ms otherwise).
        gc.collect()
        gc.freeze()
        # A node that keeps its own schedule (the real-time plant) says how long the
        # executor may wait, and does its timed work between two spins.
        timeouts = [node.spin_timeout_s for node in nodes if hasattr(node, "spin_timeout_s")]
        after_spins = [node.after_spin for node in nodes if hasattr(node, "after_spin")]
        first_finished = None
        while not stop_requested:
            done = [node.finished() for node in nodes]
            if all(done):
                break
            if any(done):
                first_finished = first_finished or time.monotonic()
                if time.monotonic() - first_finished > COMPOSED_FINISH_GRACE_S:
                    break
            spin(executor, min((timeout() for timeout in timeouts), default=IDLE_SPIN_TIMEOUT_S))
            for after_spin in after_spins:
                after_spin()
            if guard is not None:
                guard.check()
        code = 0 if stop_requested else next((c for c in (node.exit_code() for node in nodes) if c), 0)
        return code
    finally:
        for node in reversed(nodes):
            node.close()
        watchdog = exit_if_teardown_hangs(lambda: code)
        for node in reversed(nodes):
            node.destroy_node()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if rclpy.ok():
            rclpy.shutdown()
        watchdog.cancel()  # torn down in time: the caller's process goes on
