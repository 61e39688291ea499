"""ROS 2 parameter files read by one parser, as the node they configure reads them.

:func:`eh_msgs_util.parameter_files.read_parameter_file` is built on rclpy's
``parameter_dict_from_yaml_file``; what it returns is checked here against what
a node started with ``--params-file`` actually gets from rcl: the same node keys
apply (``/**``, ``/**/plant``, ``plant``, ``/rig1/plant``, ``/*/plant``), and
the values rclpy's reader would change (doubles written with an exponent,
quoted strings) come back as rcl gives them.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
import rclpy
from rclpy.node import Node

from eh_controllers.presets import PRESETS as CONTROLLER_PRESETS
from eh_msgs_util.parameter_files import ParameterFileError, PresetDirectory, key_applies, read_parameter_file
from eh_plant_sim.presets import PRESETS as PLANT_PRESETS

ROS_OWN = {"use_sim_time", "start_type_description_service"}


def _write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def _node_parameters(path: Path, name: str, namespace: str = "") -> dict:
    """What rcl gives the node ``namespace/name`` started with ``--ros-args --params-file path``."""
    context = rclpy.Context()
    rclpy.init(args=["--ros-args", "--params-file", str(path)], context=context)
    try:
        node = Node(name, namespace=namespace or None, context=context,
                    automatically_declare_parameters_from_overrides=True)
        try:
            names = [n for n in node.list_parameters([], 0).names if n not in ROS_OWN]
            values = {}
            for parameter in node.get_parameters(names):
                value = parameter.value
                values[parameter.name] = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") \
                    else value
            return values
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.parametrize("key, namespace, applies", [
    ("/**", "", True), ("/**", "rig1/a", True),
    ("/**/plant", "", True), ("/**/plant", "rig1", True), ("/**/plant", "/rig1/sub", True),
    ("plant", "", True), ("/plant", "", True), ("plant", "rig1", False),
    ("/rig1/plant", "rig1", True), ("rig1/plant", "/rig1", True), ("/rig1/plant", "", False),
    ("/*/plant", "rig1", True), ("/*/plant", "", False), ("/*/plant", "a/b", False),
    ("/**/controller", "rig1", False), ("/rig1/*", "rig1", True),
])
def test_node_keys(key, namespace, applies):
    assert key_applies(key, "plant", namespace) is applies


FILE = """\
    /**:
      ros__parameters:
        shared: 1
        overridden: from_wildcard
    /**/plant:
      ros__parameters:
        overridden: from_plant_key
        small: 1.0e-05
        tiny_list: [1.0e-16, 1.0e-14]
        mixed_exponents: [0.0001, 5.0e-05, 1.0e-05]
        quoted_true: 'true'
        quoted_number: "1.5"
        flag: true
        count: 3
        words: [a, b]
        reference:
          type: sine
          amplitude_m: 0.05
    /rig1/plant:
      ros__parameters:
        only_rig1: yes_indeed
    controller:
      ros__parameters:
        gain: 2.0
"""


@pytest.mark.parametrize("namespace", ["", "rig1"])
def test_the_same_parameters_as_rcl_gives_the_node(tmp_path: Path, namespace: str):
    path = _write(tmp_path / "params.yaml", FILE)
    ours = read_parameter_file(path, "plant", namespace)
    assert ours == _node_parameters(path, "plant", namespace)
    expected = {
        "shared": 1, "overridden": "from_plant_key", "small": 1e-05, "tiny_list": [1e-16, 1e-14],
        "mixed_exponents": [0.0001, 5e-05, 1e-05], "quoted_true": "true", "quoted_number": "1.5", "flag": True,
        "count": 3, "words": ["a", "b"], "reference.type": "sine", "reference.amplitude_m": 0.05,
    }
    if namespace:
        expected["only_rig1"] = "yes_indeed"
    assert ours == expected
    assert all(type(ours[k]) is type(v) for k, v in expected.items())
    assert read_parameter_file(path, "controller") == _node_parameters(path, "controller") == {
        "shared": 1, "overridden": "from_wildcard", "gain": 2.0}


def test_every_shipped_preset_reads_as_its_node_gets_it(tmp_path: Path):
    for presets in (PLANT_PRESETS, CONTROLLER_PRESETS):
        for name in presets.available():
            path = presets.path(name)
            assert presets.read(path) == _node_parameters(path, presets.node_name, "rig1"), path


def test_without_a_node_name_every_section(tmp_path: Path):
    path = _write(tmp_path / "params.yaml", FILE)
    everything = read_parameter_file(path)
    assert everything["gain"] == 2.0 and everything["only_rig1"] == "yes_indeed" and everything["shared"] == 1


@pytest.mark.parametrize("text, message", [
    (None, "params.yaml: no such parameter file"),
    ("plant: [unclosed\n", "params.yaml: not valid YAML"),
    ("- a list\n", "params.yaml: not a ROS 2 parameter file: expected node keys"),
    ("", "params.yaml: not a ROS 2 parameter file"),
    ("plant:\n  parameters: {a: 1}\n", "params.yaml: node key 'plant:' has no 'ros__parameters:' mapping"),
    ("/**/controller:\n  ros__parameters: {a: 1}\n",
     r"params.yaml: no parameters for node '/rig1/plant' \(node keys in the file: /\*\*/controller;"),
    ("plant:\n  ros__parameters: {a: 1}\n", r"no parameters for node '/rig1/plant'.*'/\*\*/plant:'"),
])
def test_errors_name_the_file_and_what_is_wrong(tmp_path: Path, text, message):
    path = tmp_path / "params.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(ParameterFileError, match=message):
        read_parameter_file(path, "plant", "rig1")
    assert issubclass(ParameterFileError, ValueError)


def test_preset_directory(tmp_path: Path):
    config = tmp_path / "config"
    config.mkdir()
    _write(config / "mine.yaml", "/**/plant:\n  ros__parameters:\n    mass_kg: 12.0\n")
    _write(config / "other.yaml", "/**/plant:\n  ros__parameters:\n    preset: not_other\n")
    presets = PresetDirectory("no_such_package_anywhere", "plant", config)
    assert presets.config_dirs() == [config]
    assert presets.available() == ["mine", "other"]
    assert presets.load("mine") == {"mass_kg": 12.0, "preset": "mine"}
    with pytest.raises(ParameterFileError, match=r"other.yaml: 'preset: not_other' does not match the file name"):
        presets.load("other")
    with pytest.raises(ValueError, match=r"unknown preset 'nope'; available presets: mine, other"):
        presets.path("nope")
    with pytest.raises(ValueError, match="invalid preset name '../mine'"):
        presets.path("../mine")
    with pytest.raises(ValueError, match="invalid preset name 'mine.yaml'"):
        presets.path("mine.yaml")


def test_both_presets_modules_use_it():
    plant = PLANT_PRESETS.load("guan2008_nominal")
    controller = CONTROLLER_PRESETS.load("asmc_guan2008")
    assert plant["preset"] == "guan2008_nominal" and plant["bench"] == "valve_cylinder"
    assert controller["law"] == "asmc" and controller["reference.type"] == "sine"
    assert plant == read_parameter_file(PLANT_PRESETS.path("guan2008_nominal"), "plant")
