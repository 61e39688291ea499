"""Session-wide setup of the test suite: ROS isolation and shared fixtures.

ROS isolation, done once when pytest starts and before any test module imports
rclpy (the middleware reads these variables when a context is created):

* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` for the whole session, whatever
  the caller's shell had: DDS discovery never leaves this machine. Static peers
  (``ROS_STATIC_PEERS``) are cleared for the same reason. Processes the tests
  start inherit both.
* ``ROS_DOMAIN_ID``: the session claims its own domain so that a CI run, a
  developer's test run and ``eh-bench run`` benches on the same machine never
  hear each other. The candidate IDs are 70..101; the search starts at
  ``70 + pid % 32`` and takes the first ID whose lock file it can lock
  exclusively. Lock files are ``domain_<id>.lock`` in this user's private
  directory (``eh_bench.bench.domains.lock_dir()``, never a fixed name in the
  shared temporary directory), the same files the bench runner locks, so a test
  session and a bench run never take the same ID either. The lock is a
  ``flock`` held for the life of the pytest process; the kernel drops it when
  the process ends, so a crashed session never leaks its domain. A ROS domain
  ID already set in the environment is ignored (a developer's shell often has
  the ID of a real robot); set ``EH_TEST_ROS_DOMAIN_ID`` to force one.
  The claimed ID is in the session header and in the ``ros_domain_id`` fixture.

Both ranges stay at or below 101: Fast DDS ports for higher IDs fall inside the
kernel's ephemeral port range (32768-60999), where an outgoing connection may
hold one.

Fixtures: ``repo_root`` (the repository root), ``ros_domain_id`` (this session's
ROS domain ID), ``ros_env`` (a copy of the environment for processes a test
starts, with the isolation above).

Marker: ``ros`` for slow tests that start ROS processes or run colcon
(registered in pytest.ini at the repository root); ``-m "not ros"`` skips them.
"""

from __future__ import annotations

import fcntl
import os
import subprocess
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent

TEST_DOMAIN_IDS = range(70, 102)
DOMAIN_OVERRIDE_VARIABLE = "EH_TEST_ROS_DOMAIN_ID"

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)

_domain_lock = None  # open file whose flock holds this session's domain


def _lock_dir() -> Path:
    from eh_bench.bench.domains import lock_dir

    return lock_dir()


def _try_lock(domain_id: int):
    handle = open(_lock_dir() / f"domain_{domain_id}.lock", "a+")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        return None
    return handle


def _claim_domain() -> tuple[int, object]:
    override = os.environ.get(DOMAIN_OVERRIDE_VARIABLE, "").strip()
    if override:
        if not override.isdigit() or not 0 <= int(override) <= 232:
            raise pytest.UsageError(f"{DOMAIN_OVERRIDE_VARIABLE}={override!r}: expected an integer 0..232")
        handle = _try_lock(int(override))
        if handle is None:
            raise pytest.UsageError(
                f"{DOMAIN_OVERRIDE_VARIABLE}={override}: that ROS domain is held by another "
                f"test session or bench run on this machine"
            )
        return int(override), handle
    ids = list(TEST_DOMAIN_IDS)
    start = os.getpid() % len(ids)
    for offset in range(len(ids)):
        domain_id = ids[(start + offset) % len(ids)]
        handle = _try_lock(domain_id)
        if handle is not None:
            return domain_id, handle
    raise pytest.UsageError(
        f"every ROS domain {ids[0]}-{ids[-1]} is held by another test session or bench run "
        f"on this machine; set {DOMAIN_OVERRIDE_VARIABLE} to choose one"
    )


def pytest_configure(config: pytest.Config) -> None:
    global _domain_lock
    if _domain_lock is not None:
        return
    domain_id, _domain_lock = _claim_domain()
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)


def pytest_unconfigure(config: pytest.Config) -> None:
    global _domain_lock
    if _domain_lock is not None:
        fcntl.flock(_domain_lock, fcntl.LOCK_UN)
        _domain_lock.close()
        _domain_lock = None


def pytest_report_header(config: pytest.Config) -> str:
    return (
        f"ROS isolation: ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}"
    )


@pytest.fixture(autouse=True)
def _stop_left_over_runs():
    """A run a test started and did not end (it failed first) is stopped before the next test."""
    yield
    from cli_runs import stop_left_over_runs

    stop_left_over_runs()


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root (the directory holding ros_ws/, scripts/ and tests/)."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def ros_domain_id() -> int:
    """The ROS domain ID this test session claimed (also in ``os.environ``)."""
    return int(os.environ["ROS_DOMAIN_ID"])


class _Environment(dict):
    """An environment mapping whose repr names only the ROS variables (tracebacks print fixtures)."""

    def __repr__(self) -> str:
        shown = " ".join(f"{k}={self[k]}" for k in sorted(self) if k.startswith("ROS_"))
        return f"<environment: {shown}, and {len(self)} variables in all>"


@pytest.fixture
def ros_env(ros_domain_id: int) -> dict[str, str]:
    """Environment for a process a test starts: this session's domain, discovery on localhost."""
    env = _Environment(os.environ)
    env["ROS_DOMAIN_ID"] = str(ros_domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture
def mount(tmp_path):
    """mount(options) -> an empty tmpfs mounted under tmp_path; skipped where mounting is not allowed."""
    mounted = []

    def make(options: str = "size=1m") -> Path:
        point = tmp_path / f"mnt{len(mounted)}"
        point.mkdir()
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)], capture_output=True)
        if proc.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.decode(errors='replace').strip()}")
        mounted.append(point)
        return point

    yield make
    for point in reversed(mounted):
        subprocess.run(["umount", "-l", str(point)], capture_output=True)
