"""The runner when things go wrong: clear errors, nothing lost, nothing that looks like a good run."""

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from eh_bench.bag.bagio import read_bench_bag
from eh_bench.reports.analysis import analyze

from cli_runs import start_cli
from probes import pids_of, wait_for_file_text

pytestmark = pytest.mark.ros


def _processes_mentioning(path: Path) -> list[str]:
    out = subprocess.run(["ps", "-eww", "-o", "args"], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if str(path) in line]


def test_invalid_parameter_fails_at_start_naming_it_and_leaves_no_good_looking_run(tmp_path, ros_env):
    scenario = yaml.safe_load(Path(__file__).parent.parent.joinpath(
        "scripts/eh_bench/bench/scenarios/guan2008-sine.yaml").read_text())
    scenario["name"] = "negative-volume"
    scenario["plant_overrides"] = {"volume_1_m3": -1.0e-4}
    path = tmp_path / "negative-volume.yaml"
    path.write_text(yaml.safe_dump(scenario))
    out = tmp_path / "run"
    proc = start_cli(["run", str(path), "--out", str(out), "--duration", "1"], ros_env)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 2, stdout + stderr
    assert "volume_1_m3" in stderr and "Traceback" not in stderr + stdout
    assert not out.exists(), "a failed run must not leave a directory named like a good run"
    kept = tmp_path / "run.failed"
    assert (kept / "logs" / "plant.log").exists()


def test_sigterm_to_the_runner_mid_run_stops_everything_and_keeps_a_readable_bag(tmp_path, ros_env):
    out = tmp_path / "run"
    proc = start_cli(["run", "guan2008-sine", "--duration", "60", "--out", str(out)], ros_env)
    plant_log = tmp_path / ".run.partial" / "logs" / "plant.log"
    assert wait_for_file_text(plant_log, "starting at tick 0", 60), proc.stderr.read() if proc.poll() else ""
    time.sleep(2.0)
    assert len(_processes_mentioning(tmp_path)) >= 3  # the check below is not vacuous
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stdout + stderr
    assert "Traceback" not in stdout + stderr
    assert not out.exists()
    kept = tmp_path / "run.interrupted"
    assert not _processes_mentioning(tmp_path), "every node process must have ended"
    for name in ("plant", "controller", "recorder"):
        assert "Traceback" not in (kept / "logs" / f"{name}.log").read_text()
    recording = read_bench_bag(kept / "bag")
    ticks = recording.state.ticks
    assert ticks.size > 0 and np.array_equal(ticks, np.arange(ticks.size))
    assert recording.run_status["state"] == "stopped"
    metrics = analyze(kept / "bag", tmp_path / "analysis")
    assert metrics["run_state"] == "stopped" and metrics["state_messages"] == ticks.size


def test_sigkill_of_the_recorder_leaves_a_bag_the_analysis_reports_as_truncated(tmp_path, ros_env):
    out = tmp_path / "run"
    proc = start_cli(["run", "guan2008-sine", "--duration", "60", "--out", str(out)], ros_env)
    work = tmp_path / ".run.partial"
    assert wait_for_file_text(work / "logs" / "plant.log", "starting at tick 0", 60)
    time.sleep(4.0)  # past the first 1 MiB chunk
    recorder_pids = pids_of("eh_msgs_util.recorder_node", work)
    assert recorder_pids
    os.kill(recorder_pids[0], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 2, stdout + stderr
    assert "recorder exited early" in stderr
    kept = tmp_path / "run.failed"
    assert not (kept / "bag" / "metadata.yaml").exists()
    metrics = analyze(kept / "bag", tmp_path / "analysis")
    assert metrics["truncated"] is True
    assert metrics["state_messages"] > 0


@pytest.mark.parametrize("node", ["plant", "controller", "recorder"])
def test_sigterm_to_a_node_mid_run_ends_the_run_cleanly_with_a_readable_bag(tmp_path, ros_env, node):
    out = tmp_path / "run"
    proc = start_cli(["run", "guan2008-sine", "--duration", "60", "--out", str(out)], ros_env)
    work = tmp_path / ".run.partial"
    assert wait_for_file_text(work / "logs" / "plant.log", "starting at tick 0", 60)
    time.sleep(2.0)
    module = {"plant": "eh_plant_sim.plant_node", "controller": "eh_controllers.controller_node",
              "recorder": "eh_msgs_util.recorder_node"}[node]
    pids = [int(line.split(None, 1)[0])
            for line in subprocess.run(["ps", "-eww", "-o", "pid,args"], capture_output=True,
                                       text=True).stdout.splitlines()
            if module in line and str(work) in line]
    assert len(pids) == 1
    os.kill(pids[0], signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode != 0, "a run cut short must not report success"
    assert "Traceback" not in stdout + stderr
    assert not _processes_mentioning(tmp_path), "every node process must have ended"
    kept = out if out.exists() else next(tmp_path.glob("run.*"))
    for log in (kept / "logs").glob("*.log"):
        assert "Traceback" not in log.read_text(), log.name
    ticks = read_bench_bag(kept / "bag").state.ticks
    assert ticks.size > 0 and np.array_equal(ticks, np.arange(ticks.size))
