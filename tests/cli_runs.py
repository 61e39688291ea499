"""``eh-bench`` started as a user starts it, for tests; whatever a test leaves running is stopped after it.

A test that fails before it ends its run would otherwise leave the runner and its
nodes alive: a real-time plant at SCHED_FIFO beside the tests that follow, which
then fail for want of CPU (conftest's ``_stop_left_over_runs`` calls
:func:`stop_left_over_runs` after every test).
"""

from __future__ import annotations

import signal
import subprocess
import sys

#: What the runner is given to stop its nodes and keep what they recorded before it is killed.
STOP_TIMEOUT_S = 60.0

_started: list[subprocess.Popen] = []


def start_cli(args: list[str], env, **kwargs) -> subprocess.Popen:
    """``python -m eh_bench.cli ARGS`` with text pipes for stdout and stderr."""
    process = subprocess.Popen([sys.executable, "-m", "eh_bench.cli", *args], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, **kwargs)
    _started.append(process)
    return process


def stop_left_over_runs() -> int:
    """SIGTERM to every started process still running (the runner stops its nodes), SIGKILL if it stays; how many."""
    left = [process for process in _started if process.poll() is None]
    for process in left:
        process.send_signal(signal.SIGTERM)
    for process in left:
        try:
            process.communicate(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()  # its nodes get SIGTERM from the kernel (the runner's PR_SET_PDEATHSIG)
            process.communicate()
    _started.clear()
    return len(left)
