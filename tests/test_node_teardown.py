"""A node process whose middleware teardown hangs still ends, with its own exit code (node_runtime)."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

HANGING_TEARDOWN = """
import sys, time
from eh_msgs_util.node_runtime import exit_if_teardown_hangs
code = int(sys.argv[1])
exit_if_teardown_hangs(lambda: code, timeout_s=0.5)
print("nodes closed", flush=True)
time.sleep(60)  # the middleware's teardown, blocked
"""

PROMPT_TEARDOWN = """
from eh_msgs_util.node_runtime import exit_if_teardown_hangs
exit_if_teardown_hangs(lambda: 7, timeout_s=30.0)
print("done", flush=True)
"""


@pytest.mark.parametrize("code", [0, 3])
def test_a_hung_teardown_ends_the_process_with_its_exit_code_and_says_so(code):
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", HANGING_TEARDOWN, str(code)], capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == code
    assert done.stdout == "nodes closed\n"
    assert "teardown did not finish in 0.5 s; exiting without it" in done.stderr
    assert time.monotonic() - started < 20  # generous: the timer is 0.5 s, the sleep 60 s


def test_a_process_that_ends_in_time_is_not_held_by_the_timer():
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", PROMPT_TEARDOWN], capture_output=True, text=True, timeout=30)
    assert (done.returncode, done.stdout, done.stderr) == (0, "done\n", "")
    assert time.monotonic() - started < 20  # the timer is 30 s: it did not wait for it

GIL_HOLDING_TEARDOWN = """
import re
from eh_msgs_util.node_runtime import exit_if_teardown_hangs
exit_if_teardown_hangs(lambda: 0, timeout_s=0.5)
print("nodes closed", flush=True)
re.match(r"(a+)+$", "a" * 64 + "b")  # C code that keeps the interpreter's lock for ever
"""


def test_a_teardown_that_keeps_the_interpreters_lock_is_ended_with_every_threads_stack():
    """The Python timer cannot run then; faulthandler's C watchdog can, TEARDOWN_DUMP_AFTER_S later."""
    from eh_msgs_util.node_runtime import TEARDOWN_DUMP_AFTER_S

    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", GIL_HOLDING_TEARDOWN], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert "Timeout" in done.stderr and "most recent call first" in done.stderr, done.stderr
    assert "exiting without it" not in done.stderr  # the Python timer never got to run
    assert 0.5 + TEARDOWN_DUMP_AFTER_S - 1 < time.monotonic() - started < 45

CANCELLED = """
import time
from eh_msgs_util.node_runtime import exit_if_teardown_hangs
exit_if_teardown_hangs(lambda: 7, timeout_s=0.3).cancel()
time.sleep(6.0)  # past both deadlines (0.3 s, and faulthandler 5 s later): the caller goes on
print("still here", flush=True)
"""


def test_a_cancelled_watchdog_leaves_the_process_alone():
    done = subprocess.run([sys.executable, "-c", CANCELLED], capture_output=True, text=True, timeout=30)
    assert (done.returncode, done.stdout, done.stderr) == (0, "still here\n", "")
