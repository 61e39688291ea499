"""Bad input and faults at the plant node: never applied, counted, logged once, and survived.

The plant runs as a real process; the test's probe node plays a misbehaving controller.
"""

import math
import re
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from eh_msgs_util import qos, topics
from eh_msgs_util.contract import (
    SOURCE_CLAMPED,
    SOURCE_CONTROLLER,
    SOURCE_REPLACED,
    SOURCE_WATCHDOG,
    command_layout,
    decode_info,
    state_layout,
    timing_layout,
)
from eh_plant_sim.plant_node import RECORDER_WINDOW_TICKS
from rosnodes import node_processes, spin_until

pytestmark = pytest.mark.ros

SIGNALS = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")


class Probe:
    """A controller stand-in: answers each state with ``policy(tick)`` (None = stay silent)."""

    def __init__(self, policy):
        rclpy.init()
        self.node = rclpy.create_node("probe")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.policy = policy
        self.states, self.timing, self.statuses = [], {}, []
        slayout, self.clayout, tlayout = state_layout(SIGNALS), command_layout("valve_voltage_V"), timing_layout()
        self.pub = self.node.create_publisher(JointState, topics.COMMAND, qos.SIGNAL_QOS)

        def on_state(msg):
            sample = slayout.decode(msg)
            self.states.append(sample)
            value = self.policy(sample.tick)
            if value is not None:
                self.pub.publish(self.clayout.encode(sample.tick, sample.stamp_ns, [value]))

        def on_timing(msg):
            sample = tlayout.decode(msg)
            self.timing[sample.tick] = dict(zip(tlayout.signals, sample.values))

        self.node.create_subscription(JointState, topics.STATE, on_state, qos.SIGNAL_QOS)
        self.node.create_subscription(JointState, topics.TIMING, on_timing, qos.SIGNAL_QOS)
        self.node.create_subscription(String, topics.RUN_STATUS,
                                      lambda m: self.statuses.append(decode_info(m)), qos.LATCHED_QOS)

    def spin_until(self, condition, timeout_s):
        return spin_until(self.executor, condition, timeout_s)

    def finished(self):
        return any(s["state"] in ("finished", "aborted") for s in self.statuses)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown()


def _plant(duration_s, *extra):
    return ("plant", "eh_plant_sim.plant_node",
            ["-p", f"duration_s:={duration_s}", "-p", "wait_for_state_subscribers:=1", *extra])


def _sources(probe, ticks):
    return [probe.timing[k]["command_source"] for k in ticks]


def test_non_finite_and_out_of_range_commands_are_never_applied(tmp_path, ros_domain_id):
    bad = {5: math.nan, 6: math.inf, 7: 50.0, 8: -1e9}
    probe = Probe(lambda tick: bad.get(tick, 1.0))
    try:
        with node_processes([_plant(0.1)], tmp_path, ros_domain_id) as procs:
            assert probe.spin_until(probe.finished, 60), procs["plant"].output()
            probe.spin_until(lambda: len(probe.timing) >= 100, 5)
            log = procs["plant"].output()
    finally:
        probe.close()
    # Tick k+1's record holds what was applied over [k, k+1]: the answer to tick k.
    applied = {k - 1: (probe.timing[k]["applied_command"], probe.timing[k]["command_source"])
               for k in range(1, 100)}
    assert applied[5] == (0.0, SOURCE_REPLACED) and applied[6] == (0.0, SOURCE_REPLACED)
    assert applied[7] == (10.0, SOURCE_CLAMPED) and applied[8] == (-10.0, SOURCE_CLAMPED)
    assert applied[4] == (1.0, SOURCE_CONTROLLER) and applied[9] == (1.0, SOURCE_CONTROLLER)
    status = probe.statuses[-1]
    assert status["commands_rejected"] == {"non_finite": 2, "clamped": 2, "replaced": 0}
    # Logged, rate-limited: four bad commands within a millisecond of plant time give one line.
    assert "tick 5: non-finite command nan replaced by the safe command 0" in log
    assert log.count("[WARN]") == 1
    assert all(math.isfinite(v) for s in probe.states for v in s.values)


def test_out_of_range_policy_safe_replaces_instead_of_clamping(tmp_path, ros_domain_id):
    probe = Probe(lambda tick: 50.0 if tick == 3 else 0.5)
    try:
        with node_processes([_plant(0.05, "-p", "out_of_range_commands:=safe")], tmp_path,
                            ros_domain_id) as procs:
            assert probe.spin_until(probe.finished, 60), procs["plant"].output()
            probe.spin_until(lambda: len(probe.timing) >= 50, 5)
    finally:
        probe.close()
    assert (probe.timing[4]["applied_command"], probe.timing[4]["command_source"]) == (0.0, SOURCE_REPLACED)
    assert probe.statuses[-1]["commands_rejected"]["replaced"] == 1


@pytest.mark.parametrize("mode", ["realtime", "lockstep"])
def test_watchdog_applies_the_safe_command_when_commands_stop_and_resumes(tmp_path, ros_domain_id, mode):
    silence = {"from": None, "until": None}
    started = time.monotonic()
    answered_at = []

    def policy(tick):
        # Answer for 0.3 s of wall time, go silent for 0.6 s, then answer again.
        now = time.monotonic()
        if silence["from"] is None and tick > 50 and now - started > 0.3:
            silence["from"], silence["until"] = tick, now + 0.6
        if silence["until"] is not None and now < silence["until"]:
            return None
        answered_at.append(now)
        return 2.0

    probe = Probe(policy)
    try:
        with node_processes(
            [_plant(0.0, "-p", f"clock_mode:={mode}", "-p", "watchdog_timeout_s:=0.1")],
            tmp_path, ros_domain_id,
        ) as procs:
            def resumed():
                return silence["until"] is not None and time.monotonic() > silence["until"] + 0.5
            assert probe.spin_until(resumed, 60), procs["plant"].output()
            log = procs["plant"].output()
    finally:
        probe.close()
    ticks = sorted(probe.timing)
    sources = _sources(probe, ticks)
    assert SOURCE_WATCHDOG in sources, "the watchdog never tripped"
    first = sources.index(SOURCE_WATCHDOG)
    # Safe command (valve centred) while tripped, the controller's again afterwards.
    assert all(probe.timing[k]["applied_command"] == 0.0
               for k, src in zip(ticks, sources) if src == SOURCE_WATCHDOG)
    assert SOURCE_CONTROLLER in sources[first:], "commands never took over again"
    # One line a trip, each ended by the commands' return; the silence tripped it.
    trips = [int(tick) for tick in re.findall(r"watchdog: no command within 0\.1 s at tick (\d+)", log)]
    assert len(trips) == log.count("watchdog: commands returned") >= 1, log
    assert any(tick >= silence["from"] for tick in trips), (trips, silence)
    # Another trip only where this test's own process fell silent (it runs at normal priority,
    # beside a plant at FIFO in real time): a pause of half the timeout between its answers.
    began = silence["until"] - 0.6
    stalls = sum(1 for a, b in zip(answered_at, answered_at[1:]) if b - a > 0.05 and not a <= began < b)
    assert len(trips) - 1 <= stalls, (trips, stalls, log)
    if mode == "realtime":
        # Tripped within the timeout (100 ticks) of the last command, plus scheduling slack.
        last_answered = max(k for k, src in zip(ticks[:first], sources[:first]) if src == SOURCE_CONTROLLER)
        assert ticks[first] - last_answered <= 100 + 50


WRONG_TYPE_PUBLISHER = """
import time, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("wrong_type")
pub = node.create_publisher(String, "bench/command", 10)
end = time.monotonic() + 20
while time.monotonic() < end:
    pub.publish(String(data="open the valve"))
    time.sleep(0.1)
"""


def test_publisher_of_the_wrong_type_is_named_in_one_log_line(tmp_path, ros_domain_id, ros_env):
    import subprocess
    import sys

    probe = Probe(lambda tick: 0.0)
    wrong = subprocess.Popen([sys.executable, "-c", WRONG_TYPE_PUBLISHER], env=ros_env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with node_processes([_plant(0.0)], tmp_path, ros_domain_id) as procs:
            def reported():
                return "offers std_msgs/msg/String" in procs["plant"].output()
            assert probe.spin_until(reported, 30), procs["plant"].output()
            probe.spin_until(lambda: len(probe.states) > 200, 10)
            time.sleep(1.5)  # a second check of the graph must not log it again
            log = procs["plant"].output()
    finally:
        wrong.kill()
        wrong.wait()
        probe.close()
    assert log.count("offers std_msgs/msg/String") == 1
    assert "rejected publisher /wrong_type on /bench/command" in log
    assert "the bench contract is sensor_msgs/msg/JointState" in log
    assert len(probe.states) > 200, "the plant kept running"


def test_parameters_and_faults_change_at_run_time_and_each_change_is_recorded(tmp_path, ros_domain_id):
    import json

    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rclpy.parameter import Parameter, get_parameter_value
    from rclpy.parameter_client import AsyncParameterClient

    probe = Probe(lambda tick: 0.0)
    events = []
    probe.node.create_subscription(String, topics.EVENTS, lambda m: events.append(json.loads(m.data)),
                                   qos.EVENTS_QOS)
    infos = []
    probe.node.create_subscription(String, topics.PLANT_INFO, lambda m: infos.append(decode_info(m)),
                                   qos.LATCHED_QOS)
    client = AsyncParameterClient(probe.node, "plant")
    try:
        with node_processes([_plant(0.0)], tmp_path, ros_domain_id) as procs:
            assert probe.spin_until(lambda: len(probe.states) > 100, 60), procs["plant"].output()
            assert probe.spin_until(lambda: client.services_are_ready(), 30)

            def set_parameters(*params):
                future = client.set_parameters(list(params))
                assert probe.spin_until(future.done, 30)
                return future.result().results

            ok = set_parameters(Parameter("supply_pressure_pa", value=5.0e6))
            assert ok[0].successful, ok[0].reason
            bad = set_parameters(Parameter("volume_1_m3", value=-1.0))
            assert not bad[0].successful and "volume_1_m3" in bad[0].reason
            frozen = set_parameters(Parameter("clock_mode", value="realtime"))
            assert not frozen[0].successful and "only takes effect at start-up" in frozen[0].reason
            unknown = set_parameters(Parameter("supply_presure_pa", value=5.0e6))
            assert not unknown[0].successful
            assert "unknown parameter 'supply_presure_pa' (did you mean 'supply_pressure_pa'?)" in unknown[0].reason
            # what `ros2 param set /plant inject "fault=sensor_stuck signal=p1_pa"` sends (ros2param's parser)
            typed = get_parameter_value("fault=sensor_stuck signal=p1_pa")
            fault = set_parameters(Parameter.from_parameter_msg(ParameterMsg(name="inject", value=typed)))
            assert fault[0].successful, fault[0].reason
            assert probe.spin_until(lambda: len(events) >= 2, 30), procs["plant"].output()
            probe.spin_until(lambda: any(i["parameters"]["supply_pressure_pa"] == 5.0e6 for i in infos), 10)
            fault_tick = next(e["tick"] for e in events if e["action"] == "fault")
            assert probe.spin_until(lambda: probe.states[-1].tick > fault_tick + 50, 30)
    finally:
        probe.close()
    by_action = {e["action"]: e for e in events}
    assert by_action["set"]["target"] == "supply_pressure_pa" and by_action["set"]["value"] == 5.0e6
    assert by_action["set"]["previous"] == 6.0e6 and by_action["set"]["tick"] > 100
    assert by_action["set"]["stamp_ns"] == by_action["set"]["tick"] * 1_000_000
    assert by_action["fault"]["kind"] == "sensor_stuck" and by_action["fault"]["target"] == "p1_pa"
    assert infos[-1]["parameters"]["supply_pressure_pa"] == 5.0e6
    stuck_from = by_action["fault"]["tick"]
    p1 = [s.values[3] for s in probe.states if s.tick >= stuck_from]
    assert len(p1) > 10 and len(set(p1)) == 1, "a stuck sensor repeats its value"


@pytest.mark.parametrize(
    "module, args, named",
    [
        ("eh_controllers.controller_node",
         ["-p", "controller:=asmc", "-p", "mass_range_kg:=[120.0, 80.0]", "-p", "reference.type:=sine",
          "-p", "reference.amplitude_m:=0.1", "-p", "reference.frequency_hz:=0.5"], "mass_range_kg"),
        ("eh_controllers.controller_node", ["-p", "controller:=asmc"], "trajectory"),
        ("eh_msgs_util.recorder_node", [], "output_dir is required"),
        ("eh_plant_sim.plant_node", ["-p", "mass_kg:=heavy"], "mass_kg"),
    ],
    ids=["bound-min-above-max", "missing-reference", "missing-output-dir", "wrong-type"],
)
def test_invalid_start_up_parameters_fail_naming_what_is_wrong(tmp_path, ros_domain_id, module, args, named):
    with node_processes([("node", module, args)], tmp_path, ros_domain_id) as procs:
        code = procs["node"].popen.wait(30)
        log = procs["node"].output()
    assert code == 2, log
    assert named in log and "Traceback" not in log


@pytest.mark.parametrize("stray_tick", [1.0e9, 1.0e308, 2.0**63])
def test_a_command_for_a_tick_not_yet_published_is_refused_and_cannot_lock_the_controller_out(
        tmp_path, ros_domain_id, stray_tick):
    """One stray command naming a future tick (`ros2 topic pub --once /bench/command ... position: [1e9, 0]`)
    in real time: refused and counted; the controller's own commands keep being applied."""
    sent, answered_at = [], []

    def policy(tick):
        if tick == 100 and not sent:
            # the stray command goes out first, as from another publisher on the topic
            probe.pub.publish(JointState(name=["tick", "valve_voltage_V"], position=[stray_tick, 9.0]))
            sent.append(tick)
        answered_at.append(time.monotonic())
        return 1.0

    probe = Probe(policy)
    try:
        with node_processes([_plant(1.0, "-p", "clock_mode:=realtime")], tmp_path, ros_domain_id) as procs:
            assert probe.spin_until(probe.finished, 60), procs["plant"].output()
            probe.spin_until(lambda: len(probe.timing) >= 1000, 5)
            log = procs["plant"].output()
    finally:
        probe.close()
    assert sent, "the stray command was never sent"
    status = probe.statuses[-1]
    assert status["future_commands"] == 1
    assert log.count("which has not been published yet") == 1
    after = [k for k in sorted(probe.timing) if k > 300]
    sources = _sources(probe, after)
    # The controller's 1.0 V (never the stray 9 V) is what the valve gets once the run is under way.
    assert all(probe.timing[k]["applied_command"] == 1.0 for k in after
               if probe.timing[k]["command_source"] == SOURCE_CONTROLLER)
    assert SOURCE_CONTROLLER in sources, "the controller's commands were never applied after the stray"
    # A locked-out controller trips the watchdog while it keeps answering. A trip after the stray
    # is allowed only where this test's own process fell silent (it runs at normal priority beside
    # a plant at FIFO): a pause of half the default 0.05 s timeout between its answers.
    trips = [int(t) for t in re.findall(r"watchdog: no command within 0\.05 s at tick (\d+)", log)]
    trips = len([t for t in trips if t > 100])
    stalls = sum(1 for a, b in zip(answered_at, answered_at[1:]) if b - a > 0.025)
    assert trips <= stalls, (trips, stalls, log)
    assert status["stale_commands"] < 200


def test_a_recorder_progress_for_a_tick_not_yet_published_is_refused_and_the_plant_still_waits(
        tmp_path, ros_domain_id):
    """One stray `bench/recorder_progress` of 2**64 - 1 (anyone may publish there) in lockstep, where the
    plant waits for a recorder that holds nothing: refused and counted, and the plant goes on waiting.
    Kept, it ended the wait for the rest of the run (before: all 1000 ticks ran past a silent recorder)."""
    from std_msgs.msg import UInt64

    stray = 2**64 - 1
    sent = []

    def policy(tick):
        if tick >= 100 and not sent and progress.get_subscription_count() >= 1:
            progress.publish(UInt64(data=stray))
            sent.append(tick)
        return 0.0

    probe = Probe(policy)
    progress = probe.node.create_publisher(UInt64, topics.RECORDER_PROGRESS, qos.SIGNAL_QOS)
    # a recorder's subscriptions, which the plant waits for; its progress never comes
    probe.node.create_subscription(JointState, topics.TRUTH, lambda _m: None, qos.SIGNAL_QOS)
    try:
        with node_processes([_plant(1.0, "-p", "wait_for_recorder:=true", "-p", "command_timeout_s:=1.0")],
                            tmp_path, ros_domain_id) as procs:
            assert probe.spin_until(probe.finished, 60), procs["plant"].output()
            assert procs["plant"].popen.wait(30) != 0
            log = procs["plant"].output()
    finally:
        probe.close()
    assert sent and sent[0] < RECORDER_WINDOW_TICKS, "the stray progress was not sent before the plant's window ran out"
    status = probe.statuses[-1]
    assert status["state"] == "aborted" and status["future_progress"] == 1, status
    assert log.count(f"rejected recorder progress up to tick {stray}, which has not been published yet") == 1, log
    assert "the recorder reported nothing for 1 s (it holds up to tick -1)" in log, log
    # held at the window's edge: no state beyond what a recorder holding nothing allows
    assert max(s.tick for s in probe.states) < RECORDER_WINDOW_TICKS, max(s.tick for s in probe.states)


def test_a_lockstep_plant_times_its_first_command_from_the_first_state_not_from_its_start_up(
        tmp_path, ros_domain_id):
    """A controller that comes later than ``command_timeout_s`` after the plant (started by hand, or a slow
    machine), and takes a moment over its first answer: the run goes on. Before, the plant timed that
    answer from its own start-up and aborted at tick 0 ("no command for 1 s")."""
    first_answer_s = 0.3

    def policy(tick):
        if tick == 0:
            time.sleep(first_answer_s)
        return 0.0

    with node_processes([_plant(0.2, "-p", "command_timeout_s:=1.0")], tmp_path, ros_domain_id) as procs:
        time.sleep(1.5)  # the plant waits for its controller for longer than command_timeout_s
        probe = Probe(policy)
        try:
            assert probe.spin_until(probe.finished, 60), procs["plant"].output()
            code = procs["plant"].popen.wait(30)
            log = procs["plant"].output()
        finally:
            probe.close()
    assert code == 0, log
    assert probe.statuses[-1]["state"] == "finished" and probe.statuses[-1]["last_tick"] == 199, log


def test_a_second_bench_on_the_domain_is_named_by_the_plant_and_the_controller(tmp_path, ros_domain_id):
    """Two benches started on one domain without a namespace: their states, commands and clocks mix.
    Each plant names the two controllers' command publishers and the two clocks, each controller the two
    plants' state publishers, once; a bench in its own namespace (its clock remapped into it, as the
    launch files do) is not counted. (The plants wait for subscribers they never get: nothing runs.)"""
    waiting = ["-p", "wait_for_state_subscribers:=3"]
    controller = ["-p", "controller:=asmc", "-p", "reference.type:=sine", "-p", "reference.amplitude_m:=0.1",
                  "-p", "reference.frequency_hz:=0.5"]
    specs = [
        ("plant_a", "eh_plant_sim.plant_node", waiting),
        ("plant_b", "eh_plant_sim.plant_node", waiting),
        ("plant_rig1", "eh_plant_sim.plant_node", [*waiting, "-r", "__ns:=/rig1", "-r", "/clock:=clock"]),
        ("controller_a", "eh_controllers.controller_node", controller),
        ("controller_b", "eh_controllers.controller_node", controller),
    ]
    commands = "/bench/command has 2 publishers (/controller, /controller); only the controller publishes there"
    clock = "/clock has 2 publishers (/plant, /plant); only the plant publishes there"
    states = "/bench/state has 2 publishers (/plant, /plant); only the plant publishes there"
    said = {"plant_a": [commands, clock], "plant_b": [commands, clock],
            "controller_a": [states], "controller_b": [states]}
    with node_processes(specs, tmp_path, ros_domain_id) as procs:
        deadline = time.monotonic() + 60
        while not all(text in procs[name].output() for name, texts in said.items() for text in texts):
            assert time.monotonic() < deadline, {name: procs[name].output() for name in said}
            time.sleep(0.2)
        time.sleep(2.5)  # more checks: said once
        logs = {name: procs[name].output() for name, _module, _args in specs}
    for name, texts in said.items():
        assert logs[name].count("publishers (") == len(texts), logs[name]
        assert "give each bench its own ROS_DOMAIN_ID or namespace" in logs[name]
    assert "publishers (" not in logs["plant_rig1"], logs["plant_rig1"]
