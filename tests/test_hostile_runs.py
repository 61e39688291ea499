"""`eh-bench run` used on a real machine and fed hostile input.

Two runs on one directory, OS errors (a file, a read-only or full filesystem, a mount
point, a name too long), scenario files that are wrong in every way, names that try
to leave the output directory, the runner killed with SIGKILL, a plant stalled in real
time. Each ends in one line and exit code 2 (or a run kept under a name that says what
it is), never a traceback, never a run that looks good and is not.

The tests that start ROS nodes are marked ``ros`` and run one or two short benches at
a time (2-core machine).
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from eh_bench import cli
from eh_bench.bag.bagio import read_bench_bag
from eh_bench.bench import runner
from eh_bench.bench.runner import RunError, claim_run_directory

from cli_runs import start_cli
from probes import pids_of, wait_for_file_text

REPO = Path(__file__).resolve().parents[1]
SINE = REPO / "scripts" / "eh_bench" / "bench" / "scenarios" / "guan2008-sine.yaml"


def _eh_bench(*args, env=None, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "eh_bench.cli", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=timeout)


def _one_line_error(proc, *words):
    text = proc.stdout + proc.stderr
    assert proc.returncode == 2, text
    assert "Traceback" not in text, text
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("eh-bench: error: "), proc.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def _main(capsys, *args) -> tuple[int, str, str]:
    code = cli.main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def _scenario_file(tmp_path: Path, file_name: str = "s.yaml", **changes) -> Path:
    data = yaml.safe_load(SINE.read_text())
    data.update(changes)
    path = tmp_path / file_name
    path.write_text(yaml.safe_dump(data))
    return path


# --------------------------------------------------------------------------- claiming the directory


def test_a_run_directory_is_claimed_once_and_a_second_claim_is_refused(tmp_path):
    out = tmp_path / "run"
    first = claim_run_directory(out, progress=lambda _t: None)
    try:
        with pytest.raises(RunError, match=r"in use by another eh-bench run \(process \d+\)"):
            claim_run_directory(out, progress=lambda _t: None)
        assert first.work.is_dir()
    finally:
        first.release()
    assert not (tmp_path / ".run.lock").exists()
    again = claim_run_directory(out, progress=lambda _t: None)
    again.release()


def test_default_names_taken_in_the_same_second_become_unique(tmp_path):
    out = tmp_path / "runs" / "guan2008-sine_asmc_20260101-120000"
    claims = [claim_run_directory(out, unique=True, progress=lambda _t: None) for _ in range(3)]
    try:
        assert [c.out_dir.name for c in claims] == [out.name, f"{out.name}-2", f"{out.name}-3"]
    finally:
        for c in claims:
            c.release()


def test_a_partial_run_left_by_a_killed_runner_is_kept_aside_not_deleted(tmp_path):
    stale = tmp_path / ".run.partial"
    (stale / "bag").mkdir(parents=True)
    (stale / "bag" / "bag_0.mcap").write_bytes(b"data of a run")
    said = []
    claim = claim_run_directory(tmp_path / "run", progress=said.append)
    claim.release()
    assert (tmp_path / "run.abandoned" / "bag" / "bag_0.mcap").read_bytes() == b"data of a run"
    assert said and "run.abandoned" in said[0]


# --------------------------------------------------------------------------- OS errors, checked before the run


def test_out_that_is_a_file_is_refused_in_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    _one_line_error(_eh_bench("run", "guan2008-sine", "--out", str(tmp_path / "file")), "not a directory")


def test_out_under_a_file_is_refused_in_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    _one_line_error(_eh_bench("run", "guan2008-sine", "--out", str(tmp_path / "file" / "run")),
                    "cannot write in")


def test_out_on_a_read_only_filesystem_is_refused_before_the_run(tmp_path, mount):
    point = mount("size=1m,ro")
    line = _one_line_error(_eh_bench("run", "guan2008-sine", "--out", str(point / "run")), "Read-only file system")
    assert "cannot write in" in line


def test_a_read_only_place_is_refused_when_the_check_itself_hits_it(tmp_path, monkeypatch, capsys):
    def read_only(_path):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(runner, "_lock", read_only)
    code, out, err = _main(capsys, "run", "guan2008-sine", "--out", str(tmp_path / "run"))
    assert code == 2 and "Read-only file system" in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_an_empty_mount_point_as_out_is_refused_before_the_run(tmp_path, mount):
    point = mount()
    _one_line_error(_eh_bench("run", "guan2008-sine", "--out", str(point)), "mount point")
    assert not list(tmp_path.glob(".*.partial"))


def test_a_name_the_partial_suffix_pushes_over_the_limit_is_refused(tmp_path):
    name = "r" * 250
    _one_line_error(_eh_bench("run", "guan2008-sine", "--out", str(tmp_path / name)), "bytes; at most")
    assert not list(tmp_path.iterdir())


def test_a_full_disk_while_analysing_ends_in_one_line_and_loses_nothing(tmp_path, mount):
    """`analyze` into a filesystem with no room: one line, exit 2, the bag untouched, no half metrics.json."""
    from eh_bench.benchmarks.bagmaker import make_run, write_rosbag2

    bag = write_rosbag2(tmp_path / "run" / "bag", make_run(2.0))
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    full = mount("size=64k")
    proc = _eh_bench("analyze", str(bag), "--out", str(full / "out"))
    _one_line_error(proc, "No space left on device")
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before
    assert not (full / "out" / "metrics.json").exists()


def test_analyze_into_a_read_only_place_ends_in_one_line(tmp_path, mount):
    from eh_bench.benchmarks.bagmaker import make_run, write_rosbag2

    bag = write_rosbag2(tmp_path / "run" / "bag", make_run(1.0))
    _one_line_error(_eh_bench("analyze", str(bag), "--out", str(mount("ro") / "out")), "Read-only file system")
    (tmp_path / "file").write_text("x")
    _one_line_error(_eh_bench("analyze", str(bag), "--out", str(tmp_path / "file" / "out")), "Not a directory")


# --------------------------------------------------------------------------- scenario files


@pytest.mark.parametrize("changes,words", [
    ({"targets": [1, 2]}, ["s.yaml", "targets"]),
    ({"seed": 1.7}, ["s.yaml", "seed"]),
    ({"seed": "abc"}, ["s.yaml", "seed"]),
    ({"evaluation_window_s": [True, 3]}, ["s.yaml", "evaluation_window_s"]),
    ({"duration_s": float("inf")}, ["s.yaml", "duration_s"]),
    ({"reference": [1]}, ["s.yaml", "reference"]),
    ({"name": "../../escaped"}, ["s.yaml", "name"]),
    ({"name": "a/b"}, ["s.yaml", "name"]),
    ({"plant_preset": "../../../etc/passwd"}, ["s.yaml", "plant_preset"]),
    ({"controllers": ["asmc", "../x"], "default_controller": "asmc"}, ["s.yaml", "controllers"]),
])
def test_a_wrong_scenario_file_names_the_file_and_the_field(tmp_path, changes, words):
    path = _scenario_file(tmp_path, **changes)
    _one_line_error(_eh_bench("run", str(path), "--out", str(tmp_path / "run")), *words)
    assert not (tmp_path / "run").exists() and not list(tmp_path.glob(".run*"))


def test_a_scenario_that_is_not_utf8_or_a_directory_or_a_bomb_names_the_file(tmp_path):
    bad = tmp_path / "latin.yaml"
    bad.write_bytes(SINE.read_bytes().replace(b"Guan", b"Gu\xe4n", 1))
    _one_line_error(_eh_bench("run", str(bad)), "latin.yaml", "UTF-8")
    (tmp_path / "dir.yaml").mkdir()
    _one_line_error(_eh_bench("run", str(tmp_path / "dir.yaml")), "dir.yaml", "directory")
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(SINE.read_text() + "\nplant_overrides: &a {x: 1}\n")
    _one_line_error(_eh_bench("run", str(bomb)), "bomb.yaml", "aliases")


def test_a_run_shorter_than_one_tick_is_refused(tmp_path):
    _one_line_error(_eh_bench("run", "guan2008-sine", "--duration", "1e-9", "--out", str(tmp_path / "run")),
                    "at least one tick")


def test_a_sweep_cannot_write_outside_its_directory(tmp_path):
    """The replay files of a sweep are named after the scenario; a name is never a way out of --out."""
    from dataclasses import replace

    from eh_bench.bench.scenarios import load_scenario
    from eh_bench.studies.sweep_report import inside

    path = _scenario_file(tmp_path, file_name="escape.yaml", name="../../escaped")
    _one_line_error(_eh_bench("sweep", str(path), "--samples", "1", "--out", str(tmp_path / "sweep" / "out")),
                    "name")
    assert not list(tmp_path.rglob("escaped*"))
    scenario = replace(load_scenario("guan2008-sine"), name="../../escaped")
    with pytest.raises(ValueError, match="outside"):
        inside(tmp_path / "out", tmp_path / "out" / "replay" / f"{scenario.name}.yaml")


# --------------------------------------------------------------------------- small ones


def test_list_into_a_pipe_closed_early_ends_quietly(tmp_path):
    proc = subprocess.run(f"{sys.executable} -m eh_bench.cli list | head -1", shell=True, capture_output=True,
                          text=True, timeout=60)
    assert proc.stdout.startswith("scenarios:") and proc.stderr == "", proc.stderr


def test_lock_files_and_the_dds_profile_live_in_a_private_directory(tmp_path, monkeypatch):
    import tempfile

    from eh_bench.bench.domains import lock_dir
    from eh_msgs_util import dds_profile
    from eh_msgs_util.environment import private_directory

    monkeypatch.delenv("XDG_RUNTIME_DIR", raising=False)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    # Another local user got there first: a directory of the right name that anyone may write to.
    squatted = tmp_path / f"eh_bench-{os.getuid()}"
    squatted.mkdir()
    squatted.chmod(0o777)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    private = private_directory()
    assert private != squatted and private == tmp_path / "home" / ".cache" / "eh_bench"
    assert private.stat().st_uid == os.getuid() and private.stat().st_mode & 0o077 == 0
    assert lock_dir().parent == private and dds_profile.profile_path().parent == private
    squatted.chmod(0o700)
    assert private_directory() == squatted  # once it is ours alone, it is used
    for path in (lock_dir(), dds_profile.profile_path()):
        assert Path(tempfile.gettempdir()) != path.parent


# --------------------------------------------------------------------------- over ROS


def _processes_mentioning(path: Path) -> list[str]:
    out = subprocess.run(["ps", "-eww", "-o", "pid,stat,args"], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if str(path) in line and " Z" not in line]


@pytest.mark.ros
def test_a_full_disk_while_analysing_a_run_keeps_the_run_and_says_so_in_one_line(tmp_path, monkeypatch, capsys,
                                                                                  ros_env):
    """The run's own analysis finds no room: kept as DIR.failed with its bag, one line, exit 2."""
    from eh_bench.reports import analysis

    def no_room(_metrics, path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(analysis, "write_metrics", no_room)
    code, _out, err = _main(capsys, "run", "guan2008-sine", "--duration", "1", "--out", str(tmp_path / "run"))
    assert code == 2 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "No space left on device" in err, err
    assert not (tmp_path / "run").exists()
    assert len(read_bench_bag(tmp_path / "run.failed" / "bag").state) == 1000


@pytest.mark.ros
def test_a_disk_that_fills_while_recording_stops_the_run_says_why_and_keeps_the_bag_readable(tmp_path, ros_env,
                                                                                             mount):
    """Before: the recorder's write raised in a subscription callback, its close raised the same again,
    and the run ended on a traceback of mcap's internals."""
    from eh_bench.reports.analysis import analyze

    full = mount("size=1m")  # a few seconds of the bag, and the logs
    proc = _eh_bench("run", "guan2008-sine", "--duration", "30", "--out", str(full / "run"), env=ros_env,
                     timeout=180)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 2, text
    assert "Traceback" not in text, text
    assert "the recorder exited early with code 1" in proc.stderr, proc.stderr
    assert "cannot write the bag" in proc.stderr and "No space left on device" in proc.stderr, proc.stderr
    kept = full / "run.failed"
    assert kept.is_dir() and not (full / "run").exists()
    log = (kept / "logs" / "recorder.log").read_text()
    assert "Traceback" not in log and log.count("cannot write the bag") == 1, log
    assert "bag closed unfinished, after a refused write" in log, log
    # no metadata.yaml to name messages the file does not hold; the MCAP reads to its last whole chunk
    assert not (kept / "bag" / "metadata.yaml").exists()
    metrics = analyze(kept / "bag", tmp_path / "analysis")
    assert metrics["truncated"] is True and metrics["state_messages"] > 0, metrics
    ticks = read_bench_bag(kept / "bag").state.ticks
    assert np.array_equal(ticks, np.arange(ticks.size))


@pytest.mark.ros
def test_two_runs_on_one_out_one_refuses_cleanly_the_other_succeeds(tmp_path, ros_env):
    out = tmp_path / "run"
    procs = [start_cli(["run", "guan2008-sine", "--duration", "1", "--out", str(out)], ros_env) for _ in range(2)]
    results = [p.communicate(timeout=180) + (p.returncode,) for p in procs]
    codes = sorted(r[2] for r in results)
    assert codes == [0, 2], results
    refused = next(r for r in results if r[2] == 2)
    assert "in use by another eh-bench run" in refused[1] and "Traceback" not in refused[1] + refused[0]
    assert len(refused[1].strip().splitlines()) == 1
    assert (out / "metrics.json").exists() and read_bench_bag(out / "bag").state is not None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.ros
def test_two_runs_with_default_names_started_together_both_succeed(tmp_path, ros_env):
    procs = [start_cli(["run", "guan2008-sine", "--duration", "1"], ros_env, cwd=tmp_path) for _ in range(2)]
    results = [p.communicate(timeout=240) + (p.returncode,) for p in procs]
    assert [r[2] for r in results] == [0, 0], results
    runs = sorted((tmp_path / "runs").iterdir())
    assert len(runs) == 2 and all((r / "metrics.json").exists() for r in runs), runs


@pytest.mark.ros
def test_the_nodes_die_with_a_runner_killed_by_sigkill(tmp_path, ros_env):
    proc = start_cli(["run", "guan2008-sine", "--duration", "60", "--out", str(tmp_path / "run")], ros_env)
    work = tmp_path / ".run.partial"
    assert wait_for_file_text(work / "logs" / "plant.log", "starting at tick 0", 90)
    assert len(_processes_mentioning(tmp_path)) >= 3  # the check below is not vacuous
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 20
    while _processes_mentioning(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _processes_mentioning(tmp_path), "node processes outlived their runner"


@pytest.mark.ros
def test_after_a_recorder_sigkill_the_runner_ends_within_seconds(tmp_path, ros_env):
    proc = start_cli(["run", "guan2008-sine", "--duration", "60", "--out", str(tmp_path / "run")], ros_env)
    work = tmp_path / ".run.partial"
    assert wait_for_file_text(work / "logs" / "plant.log", "starting at tick 0", 90)
    time.sleep(1.0)
    (recorder,) = pids_of("eh_msgs_util.recorder_node", work)
    os.kill(recorder, signal.SIGKILL)
    killed = time.monotonic()
    stdout, stderr = proc.communicate(timeout=60)
    assert time.monotonic() - killed < 8.0, "the runner waited for nodes with nothing left to record"
    assert proc.returncode == 2 and "recorder exited early" in stderr
    assert not _processes_mentioning(tmp_path)


@pytest.mark.ros
def test_a_plant_stall_in_real_time_is_kept_as_degraded_and_not_judged(tmp_path, ros_env):
    out = tmp_path / "run"
    proc = start_cli(["run", "guan2008-sine", "--mode", "realtime", "--duration", "6", "--out", str(out)], ros_env)
    work = tmp_path / ".run.partial"
    assert wait_for_file_text(work / "logs" / "plant.log", "starting at tick 0", 90)
    time.sleep(2.5)
    (plant,) = pids_of("eh_plant_sim.plant_node", work)
    os.kill(plant, signal.SIGSTOP)
    time.sleep(3.0)
    os.kill(plant, signal.SIGCONT)
    stdout, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 1, stdout + stderr
    assert "Traceback" not in stdout + stderr and "degraded" in stderr
    assert not out.exists()
    kept = tmp_path / "run.degraded"
    import json

    metrics = json.loads((kept / "metrics.json").read_text())
    assert metrics["degraded"] is True and metrics["judged"] is False
    assert metrics["receive_gap_max_s"] > 2.0
    assert all(t["pass"] is None and t["judged"] is False for t in metrics["targets"].values())
    assert "DEGRADED" in stdout and "PASS" not in stdout
    report = (kept / "report.md").read_text()
    assert "DEGRADED" in report and "not judged" in report and "PASS" not in report
