"""Fast DDS's shared-memory files of killed processes are removed, and nobody else's (eh_msgs_util.dds_shm)."""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from eh_msgs_util.dds_shm import MIN_AGE_S, SHM_DIRECTORY, remove_zombie_files

SEGMENT = "fastrtps_0123456789abcdef"
PORT = "fastrtps_port17411"


def _make(directory: Path, *names: str, age_s: float = 2 * MIN_AGE_S) -> None:
    stamp = time.time() - age_s
    for name in names:
        path = directory / name
        path.write_bytes(b"")
        os.utime(path, (stamp, stamp))


def _port_files(name: str, lock: str = "_el") -> tuple[str, ...]:
    return name, f"{name}{lock}", f"sem.{name}_mutex"


def test_an_unheld_old_segment_and_port_go_with_their_lock_files_and_the_ports_mutex(tmp_path):
    _make(tmp_path, SEGMENT, f"{SEGMENT}_el", *_port_files(PORT))
    removed = remove_zombie_files(tmp_path)
    assert (removed.segments, removed.ports) == ([SEGMENT], [PORT])
    assert os.listdir(tmp_path) == []
    assert "1 Fast DDS shared-memory segment(s) and 1 port(s)" in removed.describe()


def test_a_held_lock_keeps_its_files(tmp_path):
    _make(tmp_path, SEGMENT, f"{SEGMENT}_el", *_port_files(PORT, "_sl"))
    with open(tmp_path / f"{SEGMENT}_el") as segment_lock, open(tmp_path / f"{PORT}_sl") as port_lock:
        fcntl.flock(segment_lock, fcntl.LOCK_EX)
        fcntl.flock(port_lock, fcntl.LOCK_SH)  # a port's listeners share their lock
        removed = remove_zombie_files(tmp_path)
    assert not removed
    assert len(os.listdir(tmp_path)) == 5


def test_a_port_stays_while_any_of_its_lock_files_is_held(tmp_path):
    _make(tmp_path, *_port_files(PORT, "_el"), f"{PORT}_sl")
    with open(tmp_path / f"{PORT}_sl") as port_lock:
        fcntl.flock(port_lock, fcntl.LOCK_SH)
        assert not remove_zombie_files(tmp_path)
    assert remove_zombie_files(tmp_path).ports == [PORT]


def test_files_younger_than_the_bound_stay_even_unheld(tmp_path):
    """A starting participant creates its segment before it locks it: a cleaner must not race it."""
    _make(tmp_path, SEGMENT, f"{SEGMENT}_el", age_s=1.0)
    assert not remove_zombie_files(tmp_path)
    assert remove_zombie_files(tmp_path, min_age_s=0.5).segments == [SEGMENT]


def test_other_files_and_a_missing_directory_are_left_alone(tmp_path):
    _make(tmp_path, "lttng-ust-wait-6", "fastrtps_port17411", "sem.fastrtps_port17411_mutex", "fastrtps_short_el")
    assert not remove_zombie_files(tmp_path)
    assert len(os.listdir(tmp_path)) == 4  # a port without a lock file is nobody's to judge
    assert not remove_zombie_files(tmp_path / "absent")


PARTICIPANT = """
from eh_msgs_util.dds_profile import use_bench_profile
use_bench_profile()
import rclpy
from std_msgs.msg import UInt64
rclpy.init()
node = rclpy.create_node("shm_probe")
node.create_publisher(UInt64, "shm_probe", 10)
node.create_subscription(UInt64, "shm_probe", lambda _m: None, 10)
print("ready", flush=True)
rclpy.spin(node)
"""


#: A node process with no nodes: what every bench node process does before its participant starts.
NO_NODES = "from eh_msgs_util.node_runtime import run_nodes; raise SystemExit(run_nodes([]))"


def _start_participant(env) -> subprocess.Popen:
    process = subprocess.Popen([sys.executable, "-c", PARTICIPANT], env=env, stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline() == "ready\n"
    return process


def _fastdds_files() -> set[str]:
    return {name for name in os.listdir(SHM_DIRECTORY) if "fastrtps_" in name}


@pytest.mark.ros
@pytest.mark.skipif(not SHM_DIRECTORY.is_dir(), reason="no /dev/shm")
def test_a_killed_participants_files_go_and_a_live_ones_stay(ros_env):
    """Against Fast DDS itself: its lock files say who is alive, and a node process's start acts on them."""
    before = _fastdds_files()
    live = _start_participant(ros_env)
    try:
        live_files = _fastdds_files() - before
        killed = _start_participant(ros_env)
        killed_files = _fastdds_files() - before - live_files
        killed.send_signal(signal.SIGKILL)
        killed.wait(10)
        assert any(name.endswith("_el") for name in live_files) and any(n.endswith("_el") for n in killed_files)
        assert killed_files <= _fastdds_files(), "a killed participant leaves its files"
        stamp = time.time() - 2 * MIN_AGE_S  # as if they were old: only the holder of a lock keeps its files
        for name in live_files | killed_files:
            if name.endswith(("_el", "_sl")):
                os.utime(SHM_DIRECTORY / name, (stamp, stamp))
        node_process = subprocess.run([sys.executable, "-c", NO_NODES], env=ros_env, capture_output=True, text=True,
                                      timeout=60)
        assert node_process.returncode == 0, node_process.stderr
        assert re.search(r"removed [1-9]\d* Fast DDS shared-memory segment", node_process.stderr), node_process.stderr
        left = _fastdds_files()
        own_segment = {name for name in killed_files if not name.startswith(("fastrtps_port", "sem."))}
        assert own_segment and not own_segment & left, "the killed participant's segment is removed"
        assert live_files <= left, "a live participant keeps every file"
        assert live.poll() is None
    finally:
        live.send_signal(signal.SIGINT)
        with contextlib.suppress(subprocess.TimeoutExpired):
            live.wait(10)
        live.kill()  # nothing once it has ended
