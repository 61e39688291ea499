"""The ROS 2 launch files (for real installs) are valid and wire the nodes as documented.

``launch`` and ``launch_ros`` are not installable here, so the launch files are
loaded against stand-ins for the part of their API the files use, and the
resulting launch description is evaluated the way ``ros2 launch`` does: launch
arguments and their defaults, substitutions (``LaunchConfiguration``,
``PathJoinSubstitution``, ``FindPackageShare``), included launch files, and the
parameters of each ``Node`` in order (``ParameterFile`` paths and typed
``ParameterValue`` entries). The stand-ins keep the signatures and the checks of
the Jazzy classes (keyword-only arguments, what a path component may be, typed
values that must parse), so a launch file that would fail on Jazzy fails here.

What each node would then get is computed from its parameter files with
:func:`eh_msgs_util.parameter_files.read_parameter_file`, which applies the
files' node keys as rcl does: that is how the namespace test proves that the
shipped presets reach namespaced nodes. The real launch_testing tests are in
``ros_ws/src/*/test/`` and run where launch_testing is installed.
"""

from __future__ import annotations

import ast
import importlib.util
import os
import py_compile
import sys
import types
from pathlib import Path

import pytest
import yaml

from eh_msgs_util.parameter_files import ParameterFileError, read_parameter_file

LAUNCH_FILES = {
    "eh_plant_sim": ["bench.launch.py"],
    "eh_controllers": ["controller.launch.py"],
    "eh_msgs_util": ["live.launch.py", "recorder.launch.py"],
}
DEFAULT_CONFIG_FILES = {
    "eh_plant_sim": ["guan2008_nominal.yaml"],
    "eh_controllers": ["asmc_guan2008.yaml"],
}
NODE_NAMES = {"eh_plant_sim": "plant", "eh_controllers": "controller"}


def _launch_files(repo_root: Path) -> list[Path]:
    return sorted((repo_root / "ros_ws" / "src").glob("*/launch/*.py"))


def test_expected_launch_files_exist(repo_root: Path):
    found = {(p.parent.parent.name, p.name) for p in _launch_files(repo_root)}
    expected = {(package, name) for package, names in LAUNCH_FILES.items() for name in names}
    assert found == expected


def test_launch_files_compile(repo_root: Path, tmp_path: Path):
    files = _launch_files(repo_root)
    assert files
    for path in files:
        py_compile.compile(str(path), cfile=str(tmp_path / (path.name + "c")), doraise=True)
        tree = ast.parse(path.read_text(), filename=str(path))
        functions = {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}
        assert "generate_launch_description" in functions, f"{path} has no generate_launch_description()"
        # Substitutions instead of hand-made YAML parsing or path lookups at description time.
        imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        imported |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert not imported & {"yaml", "ament_index_python.packages", "os"}, f"{path} imports {imported}"


@pytest.mark.parametrize("package", DEFAULT_CONFIG_FILES)
def test_shipped_parameter_files_apply_in_any_namespace(repo_root: Path, package: str):
    """Every shipped preset is keyed /**/<node>: so --params-file works under any namespace."""
    config = repo_root / "ros_ws" / "src" / package / "config"
    node = NODE_NAMES[package]
    files = sorted(config.glob("*.yaml"))
    assert {p.name for p in files} >= set(DEFAULT_CONFIG_FILES[package])
    for path in files:
        document = yaml.safe_load(path.read_text())
        assert list(document) == [f"/**/{node}"], f"{path}: node keys {list(document)}"
        assert read_parameter_file(path, node, "rig1") == read_parameter_file(path, node)


# --- stand-ins for the launch API (Jazzy signatures) --------------------------------


class SubstitutionFailure(Exception):
    """launch.substitutions.SubstitutionFailure."""


class Substitution:
    def perform(self, context) -> str:  # pragma: no cover - every stand-in overrides it
        raise NotImplementedError


def _normalize(value, what: str) -> list:
    """launch.utilities.normalize_to_list_of_substitutions: a str, a Substitution, or an iterable of those."""
    if isinstance(value, (str, Substitution)):
        return [value]
    try:
        items = list(value)
    except TypeError:
        raise TypeError(f"{what}: expected str, Substitution or a list of them, got {type(value).__name__}") from None
    for item in items:
        if not isinstance(item, (str, Substitution)):
            raise TypeError(
                f"{what}: failed to normalize given item of type {type(item).__name__!r}, "
                "when only 'str' or 'launch.Substitution' were expected"
            )
    return items


def _perform(context, substitutions) -> str:
    return "".join(s if isinstance(s, str) else s.perform(context) for s in substitutions)


class LaunchConfiguration(Substitution):
    def __init__(self, variable_name, *, default=None):
        self.variable_name = variable_name
        self.default = None if default is None else _normalize(default, "LaunchConfiguration default")

    def perform(self, context) -> str:
        if self.variable_name in context.launch_configurations:
            return context.launch_configurations[self.variable_name]
        if self.default is not None:
            return _perform(context, self.default)
        raise SubstitutionFailure(f"launch configuration '{self.variable_name}' does not exist")


class PathJoinSubstitution(Substitution):
    """Jazzy's: each component is a str or one Substitution (lists per component came in Kilted)."""

    def __init__(self, substitutions):
        self.substitutions = _normalize(substitutions, "PathJoinSubstitution")

    def perform(self, context) -> str:
        return os.path.join(*[_perform(context, [s]) for s in self.substitutions])


class FindPackageShare(Substitution):
    def __init__(self, package):
        self.package = _normalize(package, "FindPackageShare")

    def perform(self, context) -> str:
        from ament_index_python.packages import get_package_share_directory

        return get_package_share_directory(_perform(context, self.package))


class Action:
    def __init__(self, *, condition=None):
        self.condition = condition


class LaunchDescription:
    def __init__(self, initial_entities=None, *, deprecated_reason=None):
        self.entities = list(initial_entities or [])


class DeclareLaunchArgument(Action):
    def __init__(self, name, *, default_value=None, description=None, choices=None, **kwargs):
        super().__init__(**kwargs)
        self.name = name
        self.default_value = None if default_value is None else _normalize(default_value, f"argument {name}")
        self.description = description
        self.choices = choices


class PythonLaunchDescriptionSource:
    def __init__(self, launch_file_path):
        self.location = _normalize(launch_file_path, "PythonLaunchDescriptionSource")


class IncludeLaunchDescription(Action):
    def __init__(self, launch_description_source, *, launch_arguments=None, **kwargs):
        super().__init__(**kwargs)
        assert isinstance(launch_description_source, PythonLaunchDescriptionSource), launch_description_source
        self.launch_description_source = launch_description_source
        self.launch_arguments = [(k, _normalize(v, f"launch argument {k}")) for k, v in (launch_arguments or [])]


def _yaml_typed(text: str, value_type):
    """launch.utilities.type_utils.perform_typed_substitution for the scalar types."""
    value = yaml.safe_load(text) if value_type is not str else text
    if value_type is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if value_type is not None and not isinstance(value, value_type) or (value_type is int and isinstance(value, bool)):
        raise ValueError(f"can not convert {text!r} to {value_type.__name__}")
    return value


class ParameterValue:
    def __init__(self, value, *, value_type=None):
        assert value_type in (None, bool, int, float, str), value_type
        self.value = value
        self.value_type = value_type

    def evaluate(self, context):
        if isinstance(self.value, (Substitution, list, tuple)):
            return _yaml_typed(_perform(context, _normalize(self.value, "ParameterValue")), self.value_type)
        return self.value


class ParameterFile:
    def __init__(self, param_file, *, allow_substs=False):
        if not isinstance(param_file, (os.PathLike, bytes)):
            param_file = _normalize(param_file, "ParameterFile()")
        assert isinstance(allow_substs, bool)
        self.param_file = param_file
        self.allow_substs = allow_substs

    def evaluate(self, context) -> Path:
        if isinstance(self.param_file, list):
            return Path(_perform(context, self.param_file))
        return Path(self.param_file)


# launch_ros.actions.Node's own keyword arguments; the rest go to ExecuteProcess.
_NODE_KEYWORDS = {"executable", "package", "name", "namespace", "exec_name", "parameters", "remappings",
                  "ros_arguments", "arguments"}
_EXECUTE_PROCESS_KEYWORDS = {"output", "emulate_tty", "respawn", "respawn_delay", "sigterm_timeout",
                             "sigkill_timeout", "additional_env", "cwd", "condition", "on_exit", "log_cmd"}


class Node(Action):
    def __init__(self, **kwargs):
        unknown = set(kwargs) - _NODE_KEYWORDS - _EXECUTE_PROCESS_KEYWORDS
        assert not unknown, f"launch_ros.actions.Node() got unexpected keyword arguments {sorted(unknown)}"
        assert "executable" in kwargs, "launch_ros.actions.Node() needs executable="
        super().__init__(condition=kwargs.get("condition"))
        self.kwargs = kwargs


class _Context:
    def __init__(self, launch_configurations):
        self.launch_configurations = dict(launch_configurations)


class EvaluatedNode(types.SimpleNamespace):
    """What ros2 launch would run: package, executable, node name, namespace, parameter sources in order."""

    def effective_parameters(self) -> dict:
        """The node's parameters: each file's sections for this node (rcl's key matching), then each dict."""
        out: dict = {}
        for kind, source in self.parameters:
            if kind == "file":
                out.update(read_parameter_file(source, self.name, self.namespace))
            else:
                out.update(source)
        return out


def _stub_modules() -> dict[str, types.ModuleType]:
    modules = {name: types.ModuleType(name) for name in (
        "launch", "launch.actions", "launch.launch_description_sources", "launch.substitutions",
        "launch_ros", "launch_ros.actions", "launch_ros.parameter_descriptions", "launch_ros.substitutions",
    )}
    modules["launch"].LaunchDescription = LaunchDescription
    modules["launch.actions"].DeclareLaunchArgument = DeclareLaunchArgument
    modules["launch.actions"].IncludeLaunchDescription = IncludeLaunchDescription
    modules["launch.launch_description_sources"].PythonLaunchDescriptionSource = PythonLaunchDescriptionSource
    modules["launch.substitutions"].LaunchConfiguration = LaunchConfiguration
    modules["launch.substitutions"].PathJoinSubstitution = PathJoinSubstitution
    modules["launch.substitutions"].SubstitutionFailure = SubstitutionFailure
    modules["launch_ros.actions"].Node = Node
    modules["launch_ros.parameter_descriptions"].ParameterFile = ParameterFile
    modules["launch_ros.parameter_descriptions"].ParameterValue = ParameterValue
    modules["launch_ros.substitutions"].FindPackageShare = FindPackageShare
    for name, module in modules.items():
        if "." in name:
            parent, child = name.rsplit(".", 1)
            setattr(modules[parent], child, module)
    return modules


@pytest.fixture
def launch_api(monkeypatch):
    """Install the stand-ins as launch and launch_ros for the launch files loaded in a test."""
    for name, module in _stub_modules().items():
        monkeypatch.setitem(sys.modules, name, module)
    # the launch files' helpers, imported again against these stand-ins
    monkeypatch.delitem(sys.modules, "eh_msgs_util.launch_support", raising=False)


def _load(path: Path) -> types.ModuleType:
    spec = importlib.util.spec_from_file_location(f"launch_under_test_{path.stem.replace('.', '_')}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _arguments(description: LaunchDescription) -> dict[str, DeclareLaunchArgument]:
    return {e.name: e for e in description.entities if isinstance(e, DeclareLaunchArgument)}


def launch(path: Path, **arguments: str) -> list[EvaluatedNode]:
    """Evaluate a launch file as `ros2 launch <file> name:=value ...` would, up to the processes it starts."""
    return _visit(_load(path).generate_launch_description(), _Context(arguments))


def _visit(description: LaunchDescription, context: _Context) -> list[EvaluatedNode]:
    nodes: list[EvaluatedNode] = []
    for entity in description.entities:
        if isinstance(entity, DeclareLaunchArgument):
            if entity.name not in context.launch_configurations:
                if entity.default_value is None:
                    raise RuntimeError(f"required launch argument '{entity.name}' was not provided")
                context.launch_configurations[entity.name] = _perform(context, entity.default_value)
        elif isinstance(entity, IncludeLaunchDescription):
            child = _Context(context.launch_configurations)
            for key, value in entity.launch_arguments:
                child.launch_configurations[key] = _perform(context, value)
            location = _perform(context, entity.launch_description_source.location)
            nodes += _visit(_load(Path(location)).generate_launch_description(), child)
        elif isinstance(entity, Node):
            nodes.append(_evaluate_node(entity, context))
        else:
            raise AssertionError(f"the stand-ins do not know {type(entity).__name__}")
    return nodes


def _evaluate_node(node: Node, context: _Context) -> EvaluatedNode:
    kwargs = node.kwargs

    def text(key, default=""):
        value = kwargs.get(key)
        return default if value is None else _perform(context, _normalize(value, key))

    parameters = []
    for entry in kwargs.get("parameters") or []:
        if isinstance(entry, ParameterFile):
            parameters.append(("file", entry.evaluate(context)))
        elif isinstance(entry, dict):
            parameters.append(("dict", {
                name: value.evaluate(context) if isinstance(value, ParameterValue) else value
                for name, value in entry.items()
            }))
        else:
            raise AssertionError(f"parameters entry {entry!r}: expected ParameterFile or dict")
    return EvaluatedNode(
        package=text("package"), executable=text("executable"), name=text("name"),
        namespace=text("namespace"), parameters=parameters,
        arguments=[_perform(context, _normalize(a, "arguments")) for a in kwargs.get("arguments") or []],
        remappings=[(_perform(context, _normalize(a, "remappings")), _perform(context, _normalize(b, "remappings")))
                    for a, b in kwargs.get("remappings") or []],
        output=kwargs.get("output"),
    )


def test_stand_ins_keep_the_jazzy_signatures(launch_api):
    """The checks the stand-ins make are those of Jazzy's classes, so they can fail a launch file."""
    with pytest.raises(TypeError, match="only 'str' or 'launch.Substitution'"):
        PathJoinSubstitution(["config", [LaunchConfiguration("name"), ".yaml"]])  # Kilted and later only
    with pytest.raises(TypeError):
        DeclareLaunchArgument("x", "positional default")  # keyword-only on Jazzy
    with pytest.raises(AssertionError, match="unexpected keyword"):
        Node(package="p", executable="e", node_name="n")  # the pre-Foxy name of `name`
    context = _Context({"flag": "maybe"})
    with pytest.raises(ValueError, match="bool"):
        ParameterValue(LaunchConfiguration("flag"), value_type=bool).evaluate(context)
    with pytest.raises(SubstitutionFailure, match="missing"):
        LaunchConfiguration("missing").perform(context)
    assert ParameterValue(LaunchConfiguration("n", default="2"), value_type=float).evaluate(context) == 2.0


# --- an install prefix with the packages' share directories -----------------------


@pytest.fixture
def share_prefix(tmp_path: Path, repo_root: Path, monkeypatch) -> Path:
    """An ament prefix holding the three packages' markers, launch and config files, as an install has."""
    prefix = tmp_path / "prefix"
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    for package in LAUNCH_FILES:
        (index / package).write_text("")
        for folder in ("launch", "config"):
            target = prefix / "share" / package / folder
            target.mkdir(parents=True)
            source = repo_root / "ros_ws" / "src" / package / folder
            for path in sorted(source.glob("*")) if source.is_dir() else []:
                (target / path.name).write_text(path.read_text())
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    return prefix


def _write_params(path: Path, key: str, parameters: dict) -> Path:
    path.write_text(yaml.safe_dump({key: {"ros__parameters": parameters}}))
    return path


def test_bench_launch_arguments(launch_api, share_prefix: Path):
    description = _load(share_prefix / "share/eh_plant_sim/launch/bench.launch.py").generate_launch_description()
    arguments = _arguments(description)
    assert list(arguments) == ["plant_preset", "plant_params", "controller_preset", "controller_params",
                               "duration_s", "wait_for_state_subscribers", "wait_for_command_subscribers",
                               "use_sim_time", "namespace", "log_level"]
    assert all(a.description for a in arguments.values())
    context = _Context({})
    for name, argument in arguments.items():  # in order, as ros2 launch visits them
        context.launch_configurations[name] = _perform(context, argument.default_value)
    defaults = context.launch_configurations
    assert defaults["plant_params"] == str(share_prefix / "share/eh_plant_sim/config/guan2008_nominal.yaml")
    assert defaults["controller_params"] == str(share_prefix / "share/eh_controllers/config/asmc_guan2008.yaml")
    assert {k: defaults[k] for k in ("namespace", "duration_s", "wait_for_state_subscribers",
                                     "wait_for_command_subscribers", "use_sim_time", "log_level")} == {
        "namespace": "", "duration_s": "0.0", "wait_for_state_subscribers": "1", "wait_for_command_subscribers": "1",
        "use_sim_time": "true", "log_level": "info"}


def test_bench_launch_starts_plant_and_controller(launch_api, share_prefix: Path):
    plant, controller = launch(share_prefix / "share/eh_plant_sim/launch/bench.launch.py")
    assert (plant.package, plant.executable, plant.name, plant.namespace) == ("eh_plant_sim", "plant_node",
                                                                              "plant", "")
    assert (controller.package, controller.executable, controller.name) == ("eh_controllers", "controller_node",
                                                                            "controller")
    # The preset file goes to the node as it is, then the launch arguments that override it.
    assert plant.parameters == [
        ("file", share_prefix / "share/eh_plant_sim/config/guan2008_nominal.yaml"),
        ("dict", {"duration_s": 0.0, "wait_for_state_subscribers": 1}),
    ]
    assert controller.parameters == [
        ("file", share_prefix / "share/eh_controllers/config/asmc_guan2008.yaml"),
        ("dict", {"use_sim_time": True, "wait_for_command_subscribers": 1}),
    ]
    assert plant.arguments == controller.arguments == ["--ros-args", "--log-level", "info"]
    assert plant.output == controller.output == "screen"
    parameters = plant.effective_parameters()
    assert parameters["preset"] == "guan2008_nominal" and parameters["bench"] == "valve_cylinder"
    assert controller.effective_parameters()["controller"] == "asmc"


@pytest.mark.parametrize("plant_preset, controller_preset, bench, controller_name", [
    ("huang2008_rig", "fat_amssc_huang2008", "pneumatic_cylinder", "fat-amssc"),
    ("wang2022_rig", "pid_wang2022", "pump_cylinder", "pid"),
])
def test_bench_launch_any_bench_in_a_namespace(launch_api, share_prefix: Path, plant_preset, controller_preset,
                                               bench, controller_name):
    """Namespaced nodes get the shipped presets through their /**/<node> keys, not rewritten files."""
    plant, controller = launch(share_prefix / "share/eh_plant_sim/launch/bench.launch.py",
                               plant_preset=plant_preset, controller_preset=controller_preset,
                               namespace="rig1", duration_s="8", use_sim_time="false", log_level="warn")
    assert plant.namespace == controller.namespace == "rig1"
    assert plant.parameters[0] == ("file", share_prefix / f"share/eh_plant_sim/config/{plant_preset}.yaml")
    assert plant.effective_parameters()["bench"] == bench
    assert plant.effective_parameters()["duration_s"] == 8.0
    assert controller.effective_parameters()["controller"] == controller_name
    assert controller.effective_parameters()["use_sim_time"] is False
    assert plant.arguments[-1] == controller.arguments[-1] == "warn"


def test_bench_launch_own_parameter_files(launch_api, share_prefix: Path, tmp_path: Path):
    plant_file = _write_params(tmp_path / "my_rig.yaml", "/**", {"bench": "valve_cylinder", "preset": "mine",
                                                                 "duration_s": 3.0})
    controller_file = _write_params(tmp_path / "mine.yaml", "/rig2/controller", {"controller": "pid"})
    plant, controller = launch(share_prefix / "share/eh_plant_sim/launch/bench.launch.py",
                               plant_params=str(plant_file), controller_params=str(controller_file),
                               namespace="rig2", duration_s="1.5")
    assert plant.parameters[0] == ("file", plant_file)
    assert plant.effective_parameters() == {"bench": "valve_cylinder", "preset": "mine", "duration_s": 1.5,
                                            "wait_for_state_subscribers": 1}
    assert controller.effective_parameters() == {"controller": "pid", "use_sim_time": True,
                                                 "wait_for_command_subscribers": 1}
    # The same file keyed for another namespace gives that node nothing: the node key decides.
    [other] = launch(share_prefix / "share/eh_controllers/launch/controller.launch.py",
                     controller_params=str(controller_file), namespace="rig3")
    with pytest.raises(ParameterFileError, match="no parameters for node '/rig3/controller'"):
        other.effective_parameters()


def test_bench_launch_rejects_bad_arguments(launch_api, share_prefix: Path):
    bench = share_prefix / "share/eh_plant_sim/launch/bench.launch.py"
    with pytest.raises(ValueError, match="float"):
        launch(bench, duration_s="soon")
    with pytest.raises(ValueError, match="bool"):
        launch(bench, use_sim_time="maybe")
    [plant, _] = launch(bench, plant_preset="no_such_preset")
    with pytest.raises(ParameterFileError, match="no_such_preset.yaml: no such parameter file"):
        plant.effective_parameters()


def test_controller_launch(launch_api, share_prefix: Path):
    description = _load(share_prefix / "share/eh_controllers/launch/controller.launch.py").generate_launch_description()
    assert list(_arguments(description)) == ["controller_preset", "controller_params", "use_sim_time",
                                             "wait_for_command_subscribers", "namespace", "log_level"]
    [node] = launch(share_prefix / "share/eh_controllers/launch/controller.launch.py",
                    controller_preset="absmc_dz_wang2022", namespace="/rig1")
    assert (node.package, node.executable, node.name, node.namespace) == ("eh_controllers", "controller_node",
                                                                          "controller", "/rig1")
    parameters = node.effective_parameters()
    assert parameters["controller"] == "absmc-dz" and parameters["use_sim_time"] is True
    assert parameters["preset"] == "absmc_dz_wang2022"


def test_recorder_launch(launch_api, share_prefix: Path, tmp_path: Path):
    path = share_prefix / "share/eh_msgs_util/launch/recorder.launch.py"
    description = _load(path).generate_launch_description()
    arguments = _arguments(description)
    assert list(arguments) == ["output_dir", "stop_when_run_finished", "live_port", "live_host", "live_rate_hz",
                               "namespace", "log_level"]
    assert arguments["output_dir"].default_value is None  # required
    with pytest.raises(RuntimeError, match="required launch argument 'output_dir'"):
        launch(path)
    [node] = launch(path, output_dir=str(tmp_path / "bag"), namespace="rig1", stop_when_run_finished="false")
    assert (node.package, node.executable, node.name, node.namespace) == ("eh_msgs_util", "recorder_node",
                                                                          "recorder", "rig1")
    assert node.effective_parameters() == {"output_dir": str(tmp_path / "bag"), "stop_when_run_finished": False,
                                           "live_port": -1, "live_host": "127.0.0.1", "live_rate_hz": 100.0}
    [node] = launch(path, output_dir=str(tmp_path / "bag"), live_port="8765", live_rate_hz="25")
    assert {k: v for k, v in node.effective_parameters().items() if k.startswith("live_")} == {
        "live_port": 8765, "live_host": "127.0.0.1", "live_rate_hz": 25.0}
    with pytest.raises(ValueError, match="int"):
        launch(path, output_dir=str(tmp_path / "bag"), live_port="any")


def test_live_launch(launch_api, share_prefix: Path):
    path = share_prefix / "share/eh_msgs_util/launch/live.launch.py"
    arguments = _arguments(_load(path).generate_launch_description())
    assert list(arguments) == ["host", "port", "display_rate_hz", "namespace", "log_level"]
    [node] = launch(path)
    assert (node.package, node.executable, node.name, node.namespace) == ("eh_msgs_util", "live_node", "live", "")
    assert node.effective_parameters() == {"host": "127.0.0.1", "port": 8765, "display_rate_hz": 100.0}
    [node] = launch(path, namespace="rig1", port="9000", display_rate_hz="50", log_level="debug")
    assert node.namespace == "rig1" and node.arguments == ["--ros-args", "--log-level", "debug"]
    assert node.effective_parameters() == {"host": "127.0.0.1", "port": 9000, "display_rate_hz": 50.0}
    with pytest.raises(ValueError, match="int"):
        launch(path, port="eighty")


def test_every_launched_node_follows_its_own_benchs_clock(launch_api, share_prefix: Path, tmp_path: Path):
    """/clock remapped to the relative clock: /clock in no namespace, /rig1/clock in rig1 (rcl expands
    a relative replacement in the node's namespace), so two namespaced benches keep two clocks."""
    nodes = [
        *launch(share_prefix / "share/eh_plant_sim/launch/bench.launch.py", namespace="rig1"),
        *launch(share_prefix / "share/eh_controllers/launch/controller.launch.py"),
        *launch(share_prefix / "share/eh_msgs_util/launch/recorder.launch.py", output_dir=str(tmp_path / "bag"),
                namespace="rig1"),
        *launch(share_prefix / "share/eh_msgs_util/launch/live.launch.py", namespace="rig1"),
    ]
    assert [node.name for node in nodes] == ["plant", "controller", "controller", "recorder", "live"]
    for node in nodes:
        assert node.remappings == [("/clock", "clock")], node.name
