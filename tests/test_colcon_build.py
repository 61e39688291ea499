"""The ROS workspace builds with colcon the way it would on a ROS 2 install.

One ``colcon build`` (the venv's colcon, no --symlink-install) of ros_ws/src into a
temporary build/install base, then checks of what a ROS 2 user relies on:
``ros2 run`` finds ``lib/<pkg>/<exe>``, ``ros2 pkg``/``ros2 launch`` find the ament
index marker, package.xml, config and launch files under ``share/<pkg>``, and the
installed code (not the source tree, not the editable install) is what runs once
``install/setup.bash`` is sourced.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

PACKAGES = {
    "eh_msgs_util": ["live_node", "recorder_node"],
    "eh_plant_sim": ["plant_node"],
    "eh_controllers": ["controller_node"],
}
LAUNCH_FILES = {
    "eh_plant_sim": ["bench.launch.py"],
    "eh_controllers": ["controller.launch.py"],
    "eh_msgs_util": ["live.launch.py", "recorder.launch.py"],
}
#: test/ of each package, run by `colcon test` (make colcon-test).
PACKAGE_TESTS = {
    "eh_msgs_util": ["test_copyright", "test_flake8", "test_pep257"],
    "eh_plant_sim": ["test_bench_launch", "test_copyright", "test_flake8", "test_pep257", "test_recorder_launch"],
    "eh_controllers": ["test_copyright", "test_flake8", "test_pep257"],
}
# Parameter files the launch files use by default.
DEFAULT_CONFIG_FILES = {
    "eh_plant_sim": ["guan2008_nominal.yaml"],
    "eh_controllers": ["asmc_guan2008.yaml"],
}
BUILD_TIMEOUT_S = 240


def _colcon_logs(log_base: Path) -> str:
    parts = []
    for log in sorted(log_base.glob("latest_build/*/stdout_stderr.log")):
        parts.append(f"--- {log.parent.name} ---\n{log.read_text(errors='replace')[-4000:]}")
    return "\n".join(parts)


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory, repo_root: Path) -> Path:
    colcon = Path(sys.executable).with_name("colcon")
    if not colcon.exists():
        pytest.fail(f"colcon is not installed next to {sys.executable}; run `make venv` first")
    base = tmp_path_factory.mktemp("colcon")
    env = dict(os.environ)
    # Neither the user's colcon configuration nor defaults (e.g. --symlink-install) apply.
    env["COLCON_HOME"] = str(base / "colcon_home")
    env["COLCON_DEFAULTS_FILE"] = str(base / "colcon_home" / "no-defaults.yaml")
    command = [
        str(colcon), "--log-base", str(base / "log"), "build",
        "--base-paths", str(repo_root / "ros_ws" / "src"),
        "--build-base", str(base / "build"),
        "--install-base", str(base / "install"),
    ]
    try:
        result = subprocess.run(
            command, cwd=base, env=env, stdin=subprocess.DEVNULL, capture_output=True,
            text=True, timeout=BUILD_TIMEOUT_S,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"colcon build did not finish in {BUILD_TIMEOUT_S} s\n{_colcon_logs(base / 'log')}")
    if result.returncode != 0:
        pytest.fail(
            f"colcon build failed ({result.returncode}): {shlex.join(command)}\n"
            f"{result.stdout[-4000:]}\n{result.stderr[-4000:]}\n{_colcon_logs(base / 'log')}"
        )
    return base / "install"


def _sourced(install: Path, command: str, env: dict[str, str] | None = None, timeout: float = 60):
    """Run ``command`` in bash after sourcing the install's setup.bash, as a ROS user would."""
    script = f"source {shlex.quote(str(install / 'setup.bash'))} && {command}"
    return subprocess.run(
        ["bash", "-c", script], env=env, stdin=subprocess.DEVNULL, capture_output=True,
        text=True, timeout=timeout,
    )


def test_every_package_is_built(colcon_install: Path):
    built = sorted(p.name for p in colcon_install.iterdir() if p.is_dir())
    assert set(PACKAGES) <= set(built), f"installed: {built}"
    assert (colcon_install / "setup.bash").is_file()


@pytest.mark.parametrize("package, executable", [(p, e) for p, exes in PACKAGES.items() for e in exes])
def test_executable_installed_under_lib(colcon_install: Path, package: str, executable: str):
    path = colcon_install / package / "lib" / package / executable
    assert path.is_file(), f"{path} missing; lib/{package}/ has {sorted(os.listdir(path.parent)) if path.parent.is_dir() else 'nothing'}"
    assert os.access(path, os.X_OK), f"{path} is not executable"
    shebang = path.read_text(errors="replace").splitlines()[0]
    interpreter = shebang[2:].strip().split()[0]
    assert shebang.startswith("#!") and Path(interpreter).exists(), f"{path}: bad interpreter line {shebang!r}"


@pytest.mark.parametrize("package", PACKAGES)
def test_ament_index_marker_and_package_xml(colcon_install: Path, repo_root: Path, package: str):
    prefix = colcon_install / package
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).is_file()
    package_xml = prefix / "share" / package / "package.xml"
    assert package_xml.is_file()
    assert f"<name>{package}</name>" in package_xml.read_text()
    # The license the package declares, installed beside its package.xml as ament packages do.
    assert "<license>Apache-2.0</license>" in package_xml.read_text()
    assert (prefix / "share" / package / "LICENSE").read_text() == (repo_root / "LICENSE").read_text()


@pytest.mark.parametrize("package", ["eh_plant_sim", "eh_controllers"])
def test_config_files_installed(colcon_install: Path, repo_root: Path, package: str):
    source = {p.name for p in (repo_root / "ros_ws" / "src" / package / "config").glob("*.yaml")}
    share = colcon_install / package / "share" / package / "config"
    installed = {p.name for p in share.glob("*.yaml")}
    assert installed == source, f"share/{package}/config has {sorted(installed)}, the source has {sorted(source)}"
    missing = [name for name in DEFAULT_CONFIG_FILES[package] if name not in installed]
    assert not missing, (
        f"share/{package}/config lacks {missing}, which the launch files use by default; "
        f"parameter files belong in ros_ws/src/{package}/config/ (setup.py installs config/*.yaml from there)"
    )


@pytest.mark.parametrize("package", LAUNCH_FILES)
def test_launch_files_installed(colcon_install: Path, package: str):
    share = colcon_install / package / "share" / package / "launch"
    for name in LAUNCH_FILES[package]:
        assert (share / name).is_file(), f"{share / name} missing"


def test_packages_import_from_the_install(colcon_install: Path):
    code = "import eh_msgs_util, eh_plant_sim, eh_controllers; print(eh_msgs_util.__file__, eh_plant_sim.__file__, eh_controllers.__file__)"
    result = _sourced(colcon_install, f"{shlex.quote(sys.executable)} -c {shlex.quote(code)}")
    assert result.returncode == 0, result.stderr
    for path in result.stdout.split():
        assert Path(path).resolve().is_relative_to(colcon_install.resolve()), f"imported {path}, not from the install"


@pytest.mark.parametrize("package, executable", [(p, e) for p, exes in PACKAGES.items() for e in exes])
def test_entry_point_loads_from_the_install(colcon_install: Path, package: str, executable: str):
    code = (
        "import importlib.metadata as md, inspect, sys\n"
        f"eps = [e for e in md.distribution({package!r}).entry_points if e.group == 'console_scripts' and e.name == {executable!r}]\n"
        "assert eps, 'no console_scripts entry point'\n"
        "main = eps[0].load()\n"
        "assert callable(main)\n"
        "print(inspect.getsourcefile(main))\n"
    )
    result = _sourced(colcon_install, f"{shlex.quote(sys.executable)} -c {shlex.quote(code)}")
    assert result.returncode == 0, f"{package}/{executable}:\n{result.stdout}\n{result.stderr}"
    source = Path(result.stdout.strip().splitlines()[-1]).resolve()
    assert source.is_relative_to(colcon_install.resolve()), f"{executable} runs {source}, not the installed code"


def test_installed_recorder_node_starts_and_stops_on_sigint(colcon_install: Path, tmp_path: Path, ros_env):
    """Start lib/eh_msgs_util/recorder_node as `ros2 run` would, then stop it with Ctrl-C."""
    executable = colcon_install / "eh_msgs_util" / "lib" / "eh_msgs_util" / "recorder_node"
    bag = tmp_path / "bag"
    log_path = tmp_path / "recorder.log"
    script = (
        f"source {shlex.quote(str(colcon_install / 'setup.bash'))} && "
        f"exec {shlex.quote(str(executable))} --ros-args -p output_dir:={shlex.quote(str(bag))}"
    )
    with log_path.open("w") as log:
        process = subprocess.Popen(
            ["bash", "-c", script], env=ros_env, stdin=subprocess.DEVNULL, stdout=log,
            stderr=subprocess.STDOUT, start_new_session=True,
        )
        try:
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and process.poll() is None and not bag.exists():
                time.sleep(0.1)
            assert process.poll() is None, (
                f"recorder_node exited early with code {process.returncode}:\n{log_path.read_text()}"
            )
            assert bag.exists(), f"recorder_node did not create its bag directory in 30 s:\n{log_path.read_text()}"
            time.sleep(0.5)
            process.send_signal(signal.SIGINT)
            code = process.wait(timeout=30)
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
    output = log_path.read_text()
    assert code == 0, f"recorder_node exited with {code} on SIGINT:\n{output}"
    assert "Traceback" not in output, output


def test_colcon_test_runs_each_packages_tests(colcon_install: Path, repo_root: Path):
    """`colcon test` (what `make colcon-test` runs): the packages' linters pass, launch tests skip without
    launch_testing, and `colcon test-result --verbose` reports every one of them with no failure."""
    base = colcon_install.parent
    env = dict(os.environ)
    env["COLCON_HOME"] = str(base / "colcon_home")
    env["COLCON_DEFAULTS_FILE"] = str(base / "colcon_home" / "no-defaults.yaml")
    colcon = str(Path(sys.executable).with_name("colcon"))
    command = [colcon, "--log-base", str(base / "log"), "test", "--base-paths", str(repo_root / "ros_ws" / "src"),
               "--build-base", str(base / "build"), "--install-base", str(colcon_install),
               "--return-code-on-test-failure"]
    tested = subprocess.run(command, cwd=base, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                            timeout=BUILD_TIMEOUT_S)
    results = subprocess.run([colcon, "test-result", "--test-result-base", str(base / "build"), "--verbose"],
                             cwd=base, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    logs = "\n".join(p.read_text(errors="replace")[-3000:] for p in sorted(base.glob("log/latest_test/*/stdout_stderr.log")))
    assert tested.returncode == 0, f"{shlex.join(command)}\n{tested.stdout[-3000:]}\n{tested.stderr[-3000:]}\n{logs}"
    assert results.returncode == 0, results.stdout + results.stderr
    summary = re.search(r"Summary: (\d+) tests, (\d+) errors, (\d+) failures, (\d+) skipped", results.stdout)
    assert summary, results.stdout
    total, errors, failures, skipped = map(int, summary.groups())
    assert (errors, failures) == (0, 0)
    assert total == sum(len(names) for names in PACKAGE_TESTS.values()), results.stdout + logs
    for package, names in PACKAGE_TESTS.items():
        junit = (base / "build" / package / "pytest.xml").read_text()
        # A test that ran is named after its module; a skipped module is reported as test.<module>.
        ran = set(re.findall(rf'classname="{package}\.test\.(\w+)"', junit))
        ran |= set(re.findall(rf'classname="{package}" name="test\.(\w+)"', junit))
        assert ran == set(names), f"{package}: expected {names}, the results have {sorted(ran)}"
    launch_tests = ("test_bench_launch", "test_recorder_launch")
    try:
        import launch_testing  # noqa: F401
    except ImportError:
        assert skipped == len(launch_tests), results.stdout  # skipped, saying why (pytest.importorskip)
        assert "launch_testing is not installed" in (base / "build" / "eh_plant_sim" / "pytest.xml").read_text()
    else:
        assert skipped == 0, results.stdout


def test_make_colcon_test_target(repo_root: Path):
    """The Makefile's colcon-test target builds first, then runs colcon test and colcon test-result."""
    dry = subprocess.run(["make", "-n", "colcon-test"], cwd=repo_root, capture_output=True, text=True, timeout=60,
                         stdin=subprocess.DEVNULL, env=dict(os.environ, PYTHON=sys.executable))
    assert dry.returncode == 0, dry.stderr
    lines = dry.stdout.splitlines()
    build = next(i for i, line in enumerate(lines) if "colcon build" in line)
    test = next(i for i, line in enumerate(lines) if "colcon test " in line + " " and "test-result" not in line)
    result = next(i for i, line in enumerate(lines) if "colcon test-result" in line)
    assert build < test < result
    assert "--return-code-on-test-failure" in lines[test] + lines[test + 1]
    assert "--verbose" in lines[result]
