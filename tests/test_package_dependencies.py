"""Every package declares what it imports, and nothing it does not.

For each ROS package in ros_ws/src, the Python files are parsed (ast) and every
third-party module they import, also inside functions and ``try`` blocks (an
optional dependency is still one), is mapped to its rosdep key and looked up in
package.xml: imports of the package code (its module, launch files) need an
``exec_depend`` (or ``depend``), imports of its ``test/`` files a
``test_depend`` or a run-time one. A declared ``exec_depend`` or ``test_depend``
that nothing imports fails too: that is how a test-only package ends up a
run-time dependency. The same holds for scripts/pyproject.toml and the
``eh_bench`` package: its run-time imports are its ``dependencies``, test-only
ones belong in the ``test`` extra.

A module missing from ``ROSDEP_KEYS`` fails with the request to add it, so a
new import cannot slip through undeclared.
"""

from __future__ import annotations

import ast
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

PACKAGES = ("eh_msgs_util", "eh_plant_sim", "eh_controllers")

#: Import name -> rosdep key (python3-<name>-pip: rosdep's form for a pip package
#: that rosdistro has no key for; see the comment in eh_msgs_util/package.xml).
ROSDEP_KEYS = {
    "ament_copyright": "ament_copyright",
    "ament_flake8": "ament_flake8",
    "ament_index_python": "ament_index_python",
    "ament_pep257": "ament_pep257",
    "builtin_interfaces": "builtin_interfaces",
    "diagnostic_msgs": "diagnostic_msgs",
    "eh_controllers": "eh_controllers",
    "eh_msgs_util": "eh_msgs_util",
    "eh_plant_sim": "eh_plant_sim",
    "foxglove": "python3-foxglove-sdk-pip",
    "launch": "launch",
    "launch_ros": "launch_ros",
    "launch_testing": "launch_testing",
    "launch_testing_ros": "launch_testing_ros",
    "mcap": "python3-mcap-pip",
    "numba": "python3-numba",
    "numpy": "python3-numpy",
    "pytest": "python3-pytest",
    "rcl_interfaces": "rcl_interfaces",
    "rclpy": "rclpy",
    "rosbags": "python3-rosbags-pip",
    "rosgraph_msgs": "rosgraph_msgs",
    "scipy": "python3-scipy",
    "sensor_msgs": "sensor_msgs",
    "std_msgs": "std_msgs",
    "yaml": "python3-yaml",
}

#: Import name -> distribution, for scripts/pyproject.toml.
DISTRIBUTIONS = {
    "dask": "distributed",
    "distributed": "distributed",
    "lz4": "lz4",
    "matplotlib": "matplotlib",
    "mcap": "mcap",
    "mcap_ros2": "mcap-ros2-support",
    "numpy": "numpy",
    "rosbags": "rosbags",
    "scipy": "scipy",
    "yaml": "pyyaml",
    "zstandard": "zstandard",
}
#: Installed next to eh_bench by `make venv` or a ROS 2 install, deliberately not declared (see pyproject.toml).
NOT_FROM_AN_INDEX = {"rclpy", "rosidl_runtime_py", "builtin_interfaces", "diagnostic_msgs", "rcl_interfaces",
                     "rosgraph_msgs", "sensor_msgs", "std_msgs", "eh_msgs_util", "eh_plant_sim", "eh_controllers"}


def imported_modules(files) -> dict[str, set[str]]:
    """Top-level names of the absolute imports in ``files`` -> the files importing them."""
    found: dict[str, set[str]] = {}
    for path in files:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top != "__future__" and top not in sys.stdlib_module_names:
                    found.setdefault(top, set()).add(Path(path).name)
    return found


def declared(package_xml: Path) -> tuple[set[str], set[str]]:
    """(run-time keys, test keys) of a package.xml: exec_depend/depend, test_depend."""
    root = ET.parse(package_xml).getroot()
    keys = {tag: {e.text.strip() for e in root.findall(tag)} for tag in ("depend", "exec_depend", "test_depend")}
    return keys["depend"] | keys["exec_depend"], keys["test_depend"]


def dependency_problems(package_dir: Path) -> list[str]:
    """What package_dir's package.xml lacks or has in excess, one line each (empty: all declared)."""
    name = package_dir.name
    files = [p for p in package_dir.rglob("*.py") if "build" not in p.relative_to(package_dir).parts]
    test_files = [p for p in files if p.relative_to(package_dir).parts[0] == "test"]
    # setup.py is run by the build tool (setuptools comes with ament_python).
    run_files = [p for p in files if p not in test_files and p.name != "setup.py"]
    run_deps, test_deps = declared(package_dir / "package.xml")
    problems = []
    needed_at_run_time: set[str] = set()
    needed_by_tests: set[str] = set()
    # a test helper beside the tests (test/launch_tests.py) is imported by its bare name
    test_helpers = {p.stem for p in test_files if p.parent == package_dir / "test"}
    for files_, needed in ((run_files, needed_at_run_time), (test_files, needed_by_tests)):
        for module, importers in sorted(imported_modules(files_).items()):
            if module == name or (needed is needed_by_tests and module in test_helpers):
                continue
            if module not in ROSDEP_KEYS:
                problems.append(f"{name}: '{module}' (imported by {', '.join(sorted(importers))}) has no rosdep key "
                                f"in ROSDEP_KEYS of tests/test_package_dependencies.py: add it")
                continue
            needed.add(ROSDEP_KEYS[module])
            where = "exec_depend" if needed is needed_at_run_time else "test_depend"
            ok = ROSDEP_KEYS[module] in (run_deps if needed is needed_at_run_time else run_deps | test_deps)
            if not ok:
                problems.append(f"{name}: imports '{module}' ({', '.join(sorted(importers))}) but package.xml has "
                                f"no <{where}>{ROSDEP_KEYS[module]}</{where}>")
    for key in sorted(run_deps - needed_at_run_time):
        only_tests = " (only its tests import it: make it a test_depend)" if key in needed_by_tests else ""
        problems.append(f"{name}: <exec_depend>{key}</exec_depend> but nothing in the package imports it{only_tests}")
    for key in sorted(test_deps - needed_by_tests):
        problems.append(f"{name}: <test_depend>{key}</test_depend> but no file in test/ imports it")
    return problems


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_every_import(repo_root: Path, package: str):
    problems = dependency_problems(repo_root / "ros_ws" / "src" / package)
    assert not problems, "\n".join(problems)


def test_the_check_finds_a_missing_and_a_needless_dependency(tmp_path: Path):
    package = tmp_path / "demo_pkg"
    (package / "demo_pkg").mkdir(parents=True)
    (package / "test").mkdir()
    (package / "package.xml").write_text(
        "<package format='3'><name>demo_pkg</name><exec_depend>rclpy</exec_depend>"
        "<exec_depend>python3-scipy</exec_depend><test_depend>python3-pytest</test_depend></package>"
    )
    (package / "demo_pkg" / "node.py").write_text(
        "import json\nimport rclpy\ntry:\n    import numba\nexcept ImportError:\n    numba = None\n"
    )
    (package / "demo_pkg" / "launch.py").write_text("from . import node\nfrom unknown_lib.x import y\n")
    (package / "test" / "test_it.py").write_text("import pytest\nimport scipy.integrate\n")
    problems = dependency_problems(package)
    assert any("imports 'numba'" in p and "<exec_depend>python3-numba</exec_depend>" in p for p in problems)
    assert any("'unknown_lib'" in p and "add it" in p for p in problems)
    assert any("python3-scipy" in p and "make it a test_depend" in p for p in problems)
    assert not any("rclpy" in p or "pytest" in p or "json" in p for p in problems)


def test_eh_bench_dependencies(repo_root: Path):
    """scripts/pyproject.toml: run-time imports of eh_bench are dependencies; test-only ones the test extra."""
    project = tomllib.loads((repo_root / "scripts" / "pyproject.toml").read_text())["project"]

    def names(requirements):
        return {r.split(";")[0].split("[")[0].split(">")[0].split("=")[0].split("<")[0].strip().lower()
                for r in requirements}

    runtime = names(project["dependencies"])
    test_extra = names(project.get("optional-dependencies", {}).get("test", []))
    imported = imported_modules((repo_root / "scripts" / "eh_bench").rglob("*.py"))
    needed = set()
    problems = []
    for module, importers in sorted(imported.items()):
        if module in NOT_FROM_AN_INDEX or module == "eh_bench":
            continue
        if module not in DISTRIBUTIONS:
            problems.append(f"'{module}' ({', '.join(sorted(importers))}) is not in DISTRIBUTIONS: add it")
            continue
        needed.add(DISTRIBUTIONS[module])
        if DISTRIBUTIONS[module] not in runtime:
            problems.append(f"eh_bench imports '{module}' ({', '.join(sorted(importers))}); "
                            f"{DISTRIBUTIONS[module]} is not in [project] dependencies")
    problems += [f"{d} is a run-time dependency but eh_bench never imports it" for d in sorted(runtime - needed)]
    test_imports = imported_modules((repo_root / "tests").rglob("*.py"))
    for distribution in sorted(test_extra):
        if not any(DISTRIBUTIONS.get(m) == distribution for m in test_imports):
            problems.append(f"{distribution} is in the test extra but no test imports it")
    assert not problems, "\n".join(problems)
