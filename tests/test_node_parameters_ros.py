"""Declared, described, validated node parameters, and live gain changes, over ROS.

Real node processes (tests/rosnodes.py) and a probe with rclpy's parameter client,
as ``ros2 param`` is:

* a controller gain set at run time is applied from the next tick (the commands are
  what ``ControllerTick`` computes from the recorded states with the change at that
  tick), recorded on ``bench/events`` and in ``bench/controller_info``; an unknown
  name, a value out of range, a read-only parameter and a value of the wrong type
  are refused with a reason that says why; ``/diagnostics`` carries ``plant: loop``
  and ``controller: loop``, as diagnostic_updater names statuses;
* ``describe_parameters`` shows each parameter's description with its unit, its
  range and ``read_only`` for what acts only at start-up;
* a scheduled law change (a scenario's ``controller_events``) gives bit-identical
  lockstep runs, equal to ``simulate()``, and the same change in real time;
* every declared parameter of the plant, the controller and the recorder, set at run
  time to random values of every type, is refused or taken, never a crash.
"""

from __future__ import annotations

import json
import math
import random

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from eh_controllers.controller_node import REFERENCE_DESCRIPTION
from eh_controllers.controller_tick import ControllerTick
from eh_controllers.presets import PRESETS as CONTROLLER_PRESETS
from eh_controllers.registry import make_law
from eh_controllers.trajectories import trajectory_from_mapping
from eh_msgs_util import qos, topics
from eh_msgs_util.contract import command_layout, decode_info, state_layout
from eh_msgs_util.timebase import TICK_PERIOD_NS, TICK_PERIOD_S
from eh_plant_sim.presets import PRESETS as PLANT_PRESETS
from rosnodes import node_processes, spin_until

from probes import bag_payloads

pytestmark = pytest.mark.ros

SIGNALS = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")


class Probe:
    """A node of its own rclpy context (so that tests and fixtures never share one)."""

    def __init__(self, name: str = "probe"):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._clients = {}

    def spin_until(self, condition, timeout_s: float) -> bool:
        return spin_until(self.executor, condition, timeout_s)

    def client(self, node_name: str) -> AsyncParameterClient:
        if node_name not in self._clients:
            client = AsyncParameterClient(self.node, node_name)
            assert self.spin_until(client.services_are_ready, 60), f"no parameter services of {node_name}"
            self._clients[node_name] = client
        return self._clients[node_name]

    def call(self, future, timeout_s: float = 60.0):
        assert self.spin_until(future.done, timeout_s), "no answer from the parameter service"
        return future.result()

    def set(self, node_name: str, *parameters: Parameter):
        return self.call(self.client(node_name).set_parameters(list(parameters))).results

    def get(self, node_name: str, *names: str) -> list:
        values = self.call(self.client(node_name).get_parameters(list(names))).values
        return [Parameter.from_parameter_msg(_message(name, value)).value for name, value in zip(names, values)]

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def _message(name, value):
    from rcl_interfaces.msg import Parameter as ParameterMsg

    return ParameterMsg(name=name, value=value)


# --------------------------------------------------------------------- a live gain change
def test_a_gain_set_at_run_time_acts_from_the_next_tick_and_is_recorded(tmp_path, ros_domain_id):
    probe = Probe()
    states, commands, events, infos = {}, {}, [], []
    slayout, clayout = state_layout(SIGNALS), command_layout("valve_voltage_V")
    node = probe.node

    def on_state(msg):
        sample = slayout.decode(msg)
        states[sample.tick] = tuple(sample.values)

    def on_command(msg):
        sample = clayout.decode(msg)
        commands[sample.tick] = sample.values[0]

    node.create_subscription(JointState, topics.STATE, on_state, qos.SIGNAL_QOS)
    node.create_subscription(JointState, topics.COMMAND, on_command, qos.SIGNAL_QOS)
    node.create_subscription(String, topics.EVENTS, lambda m: events.append(json.loads(m.data)), qos.EVENTS_QOS)
    node.create_subscription(String, topics.CONTROLLER_INFO, lambda m: infos.append(decode_info(m)),
                             qos.LATCHED_QOS)
    statuses = set()
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS,
                             lambda m: statuses.update((s.name, s.hardware_id) for s in m.status),
                             qos.DIAGNOSTICS_READER_QOS)
    plant = ("plant", "eh_plant_sim.plant_node",
             ["--params-file", str(PLANT_PRESETS.path("guan2008_nominal")), "-p", "duration_s:=0.0",
              "-p", "wait_for_state_subscribers:=2", "-p", "command_timeout_s:=60.0"])
    controller = ("controller", "eh_controllers.controller_node",
                  ["--params-file", str(CONTROLLER_PRESETS.path("asmc_guan2008")),
                   "-p", "wait_for_command_subscribers:=2"])
    try:
        with node_processes([controller, plant], tmp_path, ros_domain_id) as procs:
            log = lambda: procs["plant"].output() + procs["controller"].output()  # noqa: E731
            assert probe.spin_until(lambda: len(states) > 300, 90), log()
            [ok] = probe.set("controller", Parameter("lambda_per_s", value=8.0))
            assert ok.successful, ok.reason
            assert probe.spin_until(lambda: any(e.get("node") == "controller" for e in events), 30), log()
            change_tick = next(e["tick"] for e in events if e.get("node") == "controller")
            assert probe.spin_until(lambda: len(commands) > change_tick + 300, 60), log()
            refused = {
                "unknown": probe.set("controller", Parameter("lamda_per_s", value=8.0))[0],
                "out of range": probe.set("controller", Parameter("lambda_per_s", value=-1.0))[0],
                "not finite": probe.set("controller", Parameter("lambda_per_s", value=math.nan))[0],
                "wrong type": probe.set("controller", Parameter("lambda_per_s", value=8))[0],
                "read-only": probe.set("controller", Parameter("mass_kg", value=90.0))[0],
                "start-up only (a law's own rule)": probe.set("controller", Parameter("l1_m", value=0.3))[0],
                "node setting": probe.set("controller", Parameter("controller", value="pid"))[0],
            }
            assert probe.get("controller", "lambda_per_s") == [8.0]
            # diagnostics named as diagnostic_updater names a task's status, the hardware what it runs
            wanted = {("plant: loop", "valve_cylinder"), ("controller: loop", "asmc")}
            assert probe.spin_until(lambda: wanted <= statuses, 30), statuses
            assert probe.spin_until(lambda: infos and infos[-1]["parameters"]["lambda_per_s"] == 8.0, 30)
            last = max(commands)
    finally:
        probe.close()

    for what, result in refused.items():
        assert not result.successful and result.reason, what
    assert "unknown parameter 'lamda_per_s' (did you mean 'lambda_per_s'?)" in refused["unknown"].reason
    assert "lambda_per_s" in refused["out of range"].reason and "out of range" in refused["out of range"].reason
    assert "must be finite" in refused["not finite"].reason
    assert "is a double, got an integer 8: write 8.0" in refused["wrong type"].reason
    for what in ("read-only", "start-up only (a law's own rule)", "node setting"):
        assert "only takes effect at start-up" in refused[what].reason, what

    [record] = [e for e in events if e.get("node") == "controller"]  # one change, the refused ones none
    assert record["action"] == "set" and record["target"] == "lambda_per_s" and record["reason"] == "parameter"
    preset = CONTROLLER_PRESETS.load("asmc_guan2008")
    assert (record["value"], record["previous"]) == (8.0, preset["lambda_per_s"])
    assert record["stamp_ns"] == change_tick * TICK_PERIOD_NS and record["time_s"] == change_tick * TICK_PERIOD_S
    assert infos[0]["parameters"]["lambda_per_s"] == preset["lambda_per_s"]
    assert infos[-1]["parameters"]["lambda_per_s"] == 8.0

    # The law with the change at that tick, on the states the controller answered, gives
    # the commands it sent, bit for bit; without the change, the same up to that tick only.
    ticks = range(min(last, max(states)) + 1)
    assert all(k in states and k in commands for k in ticks), "the probe saw every state and command"
    reference = {k.split(".", 1)[1]: v for k, v in preset.items() if k.startswith("reference.")}

    def replay(events_):
        core = ControllerTick(make_law("asmc", {"preset": "asmc_guan2008", "law": "asmc"}),
                              trajectory_from_mapping(reference), SIGNALS, events_)
        out = []
        for k in ticks:
            core.apply_due_events(k)
            out.append(core.answer(k, states[k])[0])
        return np.array(out)

    sent = np.array([commands[k] for k in ticks])
    changed = replay([{"time_s": change_tick * TICK_PERIOD_S, "set": {"lambda_per_s": 8.0}}])
    unchanged = replay([])
    assert np.array_equal(sent, changed)
    assert np.array_equal(sent[:change_tick], unchanged[:change_tick])
    assert sent[change_tick] != unchanged[change_tick], "the new gain acts at the tick it is recorded with"


# ------------------------------------------------------- nodes waiting: describe and fuzz
def _plant_args():
    return ["--params-file", str(PLANT_PRESETS.path("guan2008_nominal")), "-p", "start_timeout_s:=3600.0"]


class TestWaitingNodes:
    """Plant, controller and recorder started and left waiting (no run): their parameter services."""

    @pytest.fixture(scope="class")
    def nodes(self, tmp_path_factory, ros_domain_id):
        base = tmp_path_factory.mktemp("waiting")
        specs = [
            ("plant", "eh_plant_sim.plant_node", _plant_args()),
            ("controller", "eh_controllers.controller_node",
             ["--params-file", str(CONTROLLER_PRESETS.path("asmc_guan2008"))]),
            ("recorder", "eh_msgs_util.recorder_node", ["-p", f"output_dir:={base / 'bag'}"]),
        ]
        probe = Probe("parameter_probe")
        try:
            with node_processes(specs, base, ros_domain_id) as procs:
                for name in procs:
                    probe.client(name)
                yield probe, procs
        finally:
            probe.close()

    def test_describe_shows_description_unit_range_and_read_only(self, nodes):
        from rcl_interfaces.msg import ParameterType

        from eh_controllers.controller_node import ControllerSettings
        from eh_controllers.laws.guan2008_asmc import Guan2008Params
        from eh_msgs_util.params import parameter_facts
        from eh_msgs_util.recorder_node import RecorderSettings
        from eh_plant_sim.models.valve_cylinder import ValveCylinderModel, ValveCylinderParams
        from eh_plant_sim.plant_node import PlantSettings

        probe, _procs = nodes

        def describe(node_name, cls, names, startup_only=frozenset()):
            found = probe.call(probe.client(node_name).describe_parameters(list(names))).descriptors
            described = dict(zip(names, found))
            for name, message in described.items():  # what the dataclass field says, ROS says
                facts = parameter_facts(cls, name, startup_only)
                assert message.name == name
                assert (message.description, message.additional_constraints, message.read_only) == (
                    facts.description, facts.additional_constraints, facts.read_only), name
                assert [(r.from_value, r.to_value) for r in message.floating_point_range] == (
                    [facts.floating_point_range[:2]] if facts.floating_point_range else []), name
                assert [(r.from_value, r.to_value) for r in message.integer_range] == (
                    [facts.integer_range[:2]] if facts.integer_range else []), name
            return described

        startup_only = ValveCylinderModel.startup_only_parameters
        model = describe("plant", ValveCylinderParams,
                         ["supply_pressure_pa", "bulk_modulus_pa", "stroke_m", "seed", "initial_position_m"],
                         startup_only)
        supply = model["supply_pressure_pa"]
        assert supply.type == ParameterType.PARAMETER_DOUBLE and not supply.read_only
        assert supply.description.endswith(" [Pa]") and supply.additional_constraints  # 0 < ...: said in words
        assert model["bulk_modulus_pa"].description.endswith(" [Pa]")
        assert model["stroke_m"].description.endswith(" [m]")
        seed = model["seed"]
        assert seed.read_only and seed.type == ParameterType.PARAMETER_INTEGER
        assert [(r.from_value, r.to_value) for r in seed.integer_range] == [(0, 2**63 - 1)]
        assert model["initial_position_m"].read_only, "a model's startup_only_parameters are read-only"

        settings = describe("plant", PlantSettings, ["clock_mode", "duration_s", "realtime_spin_s", "inject"])
        assert settings["clock_mode"].read_only
        assert settings["clock_mode"].additional_constraints == "one of 'lockstep', 'realtime'"
        assert settings["duration_s"].description.endswith(" [s]")
        assert [(r.from_value, r.to_value) for r in settings["realtime_spin_s"].floating_point_range] == [
            (0.0, TICK_PERIOD_S)]
        assert not settings["inject"].read_only

        law = describe("controller", Guan2008Params, ["lambda_per_s", "h_gain", "mass_kg", "l1_m"])
        gain = law["lambda_per_s"]
        assert gain.description.endswith(" [1/s]") and not gain.read_only
        assert gain.additional_constraints == "0 < lambda_per_s"
        assert law["h_gain"].description.endswith(" [m^2/s]") and not law["h_gain"].read_only
        assert law["mass_kg"].read_only and law["mass_kg"].description.endswith(" [kg]")
        assert law["l1_m"].read_only
        own = describe("controller", ControllerSettings, ["controller", "events"])
        assert own["controller"].read_only and "'asmc'" in own["controller"].additional_constraints
        assert own["events"].read_only
        [reference] = probe.call(probe.client("controller").describe_parameters(["reference.type"])).descriptors
        assert reference.read_only and reference.description == REFERENCE_DESCRIPTION

        recorder = describe("recorder", RecorderSettings, ["finish_grace_s", "output_dir"])
        assert recorder["finish_grace_s"].description.endswith(" [s]") and recorder["finish_grace_s"].read_only
        assert recorder["finish_grace_s"].additional_constraints == "0 <= finish_grace_s"

    def test_random_values_of_every_type_are_refused_or_taken_never_a_crash(self, nodes):
        from rcl_interfaces.msg import ParameterType

        probe, procs = nodes
        rng = random.Random(20260)
        outcomes = {}
        for node_name in ("plant", "controller", "recorder"):
            counts = outcomes.setdefault(node_name, {"taken": 0, "refused": 0})
            client = probe.client(node_name)
            names = sorted(probe.call(client.list_parameters()).result.names)
            assert len(names) > (40 if node_name != "recorder" else 4), names
            descriptors = dict(zip(names, probe.call(client.describe_parameters(names)).descriptors))
            for name in names:
                before = probe.get(node_name, name)[0]
                values = _random_values(rng)
                results = probe.set(node_name, *(Parameter(name, value=v) for v in values))
                assert len(results) == len(values)
                described = descriptors[name]
                taken = None
                for value, result in zip(values, results):
                    sent = Parameter(name, value=value)
                    assert isinstance(result.successful, bool)
                    if not result.successful:
                        assert result.reason and len(result.reason) < 1000, (node_name, name, value)
                        counts["refused"] += 1
                        continue
                    counts["taken"] += 1
                    taken = sent.value
                    assert not described.read_only, (node_name, name, value)
                    assert described.dynamic_typing or sent.type_.value == described.type, (node_name, name, value)
                    if described.type == ParameterType.PARAMETER_DOUBLE:
                        assert math.isfinite(value), (node_name, name, value)
                after = probe.get(node_name, name)[0]
                expected = before if taken is None else taken
                assert _same(after, expected), (node_name, name, after, expected)
            assert procs[node_name].popen.poll() is None, procs[node_name].output()
            # and it still answers
            assert sorted(probe.call(client.list_parameters()).result.names) == names
        # valid values of the live parameters are taken (the test is not vacuous); the recorder takes nothing
        assert outcomes["plant"]["taken"] > 10 and outcomes["controller"]["taken"] > 10, outcomes
        assert outcomes["recorder"]["taken"] == 0, outcomes
        for name, process in procs.items():
            assert process.popen.poll() is None, f"{name} ended:\n{process.output()}"
            assert "Traceback" not in process.output(), process.output()


HUGE_CHARS = 300_000


def _random_values(rng: random.Random) -> list:
    """Values of every ROS parameter type: edge cases and random draws."""
    printable = "".join(chr(c) for c in range(32, 127))
    word = "".join(rng.choice(printable) for _ in range(rng.randint(1, 40)))
    return [
        rng.choice([0, 1, -1, 2**63 - 1, -(2**63)]), rng.randint(-(10**12), 10**12),
        0.0, rng.uniform(-1e3, 1e3), rng.choice([1e-300, 5e-324, -1e308, 1e308]),
        math.nan, math.inf, -math.inf,
        "", word, "x" * HUGE_CHARS, "[" * 5000, '{"fault": "sensor_stuck", "signal": "p1_pa"}',
        True, False,
        [rng.uniform(-1.0, 1.0) for _ in range(rng.randint(1, 12))], [math.nan, 1.0], [1, 2],
        ["a", word], [True, False],
    ]


def _same(a, b) -> bool:
    a, b = (list(v) if not isinstance(v, (str, bytes)) and hasattr(v, "__len__") else v for v in (a, b))
    return repr(a) == repr(b)


# ------------------------------------------------------------ a scheduled law change

def _controller_events(bag_dir):
    from rclpy.serialization import deserialize_message

    records = [json.loads(deserialize_message(data, String).data) for data in bag_payloads(bag_dir, "/bench/events")]
    return [r for r in records if r.get("node") == "controller"]


def test_a_scheduled_law_change_gives_bit_identical_lockstep_runs_equal_to_simulate(tmp_path):
    from eh_bench.bag.bagio import read_bench_bag
    from eh_bench.bench.inprocess import simulate
    from eh_bench.bench.runner import run_bench
    from eh_bench.bench.scenarios import Scenario, load_scenario

    base = load_scenario("guan2008-sine")
    scenario = Scenario.from_mapping({
        **base.to_mapping(), "name": "guan2008-sine-gain-step",
        "controller_events": [{"time_s": 0.4, "set": {"lambda_per_s": 8.0, "h_gain": 10.0}}],
    })
    quiet = lambda _text: None  # noqa: E731
    first = run_bench(scenario, "asmc", tmp_path / "a", duration_s=1.0, seed=3, progress=quiet)
    second = run_bench(scenario, "asmc", tmp_path / "b", duration_s=1.0, seed=3, progress=quiet)
    a, b = bag_payloads(first.bag_dir, "/bench/command"), bag_payloads(second.bag_dir, "/bench/command")
    assert len(a) == 1000 and a == b

    run = simulate(scenario, "asmc", duration_s=1.0, seed=3)
    recorded = read_bench_bag(first.bag_dir)
    assert np.array_equal(recorded.command.values[:, 0], run.command)
    plain = simulate(base, "asmc", duration_s=1.0, seed=3)
    assert np.array_equal(plain.command[:400], run.command[:400]) and plain.command[400] != run.command[400]

    for out in (first, second):
        records = _controller_events(out.bag_dir)
        assert [(r["tick"], r["target"], r["value"], r["reason"]) for r in records] == [
            (400, "lambda_per_s", 8.0, "event"), (400, "h_gain", 10.0, "event")]
    assert [{k: v for k, v in r.items() if k != "stamp_ns"} for r in _controller_events(first.bag_dir)] == (
        run.controller_events)
    assert recorded.controller_info["parameters"]["lambda_per_s"] == 8.0

    # real time: the same change at the same tick (the controller answers every state)
    realtime = run_bench(scenario, "asmc", tmp_path / "rt", duration_s=1.0, seed=3, mode="realtime",
                         progress=quiet)
    assert [(r["tick"], r["target"]) for r in _controller_events(realtime.bag_dir)] == [
        (400, "lambda_per_s"), (400, "h_gain")]
    assert read_bench_bag(realtime.bag_dir).controller_info["parameters"]["h_gain"] == 10.0
