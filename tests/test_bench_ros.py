"""The whole bench over ROS 2: plant, controller and recorder as separate processes.

launch_testing style: real node processes; a probe node on the topics; and the
runner's recording checked with two independent readers (rosbags, mcap).
"""

import signal
import threading
import time
from contextlib import contextmanager

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState

from eh_bench.bench.parameter_files import (
    controller_node_parameters,
    plant_node_parameters,
    write_parameter_file,
)
from eh_bench.bench.runner import run_bench
from eh_bench.bench.scenarios import load_scenario
from eh_msgs_util import qos, topics
from eh_msgs_util.contract import command_layout, state_layout
from eh_msgs_util.timebase import CLOCK_EVERY_TICKS, TICK_PERIOD_NS
from rosnodes import node_processes, spin_until

pytestmark = pytest.mark.ros

SIGNALS = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")


def _parameter_files(tmp_path, duration_s, seed, recorder):
    """The plant's and the controller's parameter files for guan2008-sine with asmc, as the runner writes them."""
    scenario = load_scenario("guan2008-sine")
    plant_file = write_parameter_file(
        tmp_path / "plant.yaml", "plant",
        plant_node_parameters(scenario, "asmc", duration_s, seed=seed, mode="lockstep", state_subscribers=2,
                              recorder=recorder),
    )
    controller_file = write_parameter_file(
        tmp_path / "controller.yaml", "controller",
        controller_node_parameters(scenario, "asmc", command_subscribers=2, wait_for_recorder=recorder),
    )
    return plant_file, controller_file


def test_probe_sees_state_at_1khz_sim_time_and_the_loop_closed(tmp_path, ros_domain_id):
    """Plant and controller processes; the probe listens as a third party."""
    duration = 2.0
    plant_file, controller_file = _parameter_files(tmp_path, duration, seed=3, recorder=False)
    rclpy.init()
    probe = rclpy.create_node("probe")
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    states, commands, arrivals = {}, {}, []
    slayout, clayout = state_layout(SIGNALS), command_layout("valve_voltage_V")

    def on_state(msg):
        sample = slayout.decode(msg)
        states[sample.tick] = sample
        arrivals.append(time.monotonic())

    def on_command(msg):
        sample = clayout.decode(msg)
        commands[sample.tick] = sample

    probe.create_subscription(JointState, topics.STATE, on_state, qos.SIGNAL_QOS)
    probe.create_subscription(JointState, topics.COMMAND, on_command, qos.SIGNAL_QOS)
    try:
        with node_processes(
            [
                ("controller", "eh_controllers.controller_node", ["--params-file", str(controller_file)]),
                ("plant", "eh_plant_sim.plant_node", ["--params-file", str(plant_file)]),
            ],
            tmp_path, ros_domain_id,
        ) as procs:
            # The ROS graph, mid-run: the controller node reads the state (and the run's status,
            # to end with it; /clock for sim time), never the truth, which the plant publishes for
            # the recorder alone.
            def discovered():
                return len(states) >= 100 and {("controller", "/"), ("plant", "/")} <= set(
                    probe.get_node_names_and_namespaces())

            assert spin_until(executor, discovered, 60), probe.get_node_names_and_namespaces()
            subscribed = {topic for topic, _types in probe.get_subscriber_names_and_types_by_node("controller", "/")}
            published = {topic for topic, _types in probe.get_publisher_names_and_types_by_node("plant", "/")}
            done = spin_until(executor, lambda: len(states) >= 2000 and len(commands) >= 2000, 120)
            assert done, procs["plant"].output() + procs["controller"].output()
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown()
    assert "/bench/truth" in published and "/bench/state" in published
    assert "/bench/state" in subscribed and "/bench/truth" not in subscribed
    assert subscribed <= {"/bench/state", "/bench/run_status", "/clock", "/parameter_events"}, subscribed

    ticks = sorted(states)
    assert ticks == list(range(2000))
    # Sim time: one state per 1 ms of plant time, every tick answered by a command naming it.
    assert all(states[k].stamp_ns == k * TICK_PERIOD_NS for k in ticks)
    assert sorted(commands) == ticks
    assert all(commands[k].stamp_ns == states[k].stamp_ns for k in ticks)
    # The loop is closed: the piston follows 0.1 sin(pi t) to within a millimetre after 1 s.
    t = np.array(ticks) * 1e-3
    x = np.array([states[k].values[0] for k in ticks])
    late = t >= 1.0
    assert np.max(np.abs(x[late] - 0.1 * np.sin(np.pi * t[late]))) < 1e-3
    # Wall-clock sanity only (no timing claim): the stream kept flowing.
    wall = arrivals[-1] - arrivals[0]
    assert wall < 60, f"2000 lockstep ticks took {wall:.1f} s"


def _bag_topic_counts_with_rosbags(bag_dir):
    counts = {}
    with AnyReader([bag_dir]) as reader:
        for connection, _timestamp, rawdata in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            if connection.topic == "/bench/state" and counts[connection.topic] == 1:
                msg = reader.deserialize(rawdata, connection.msgtype)
                assert list(msg.name) == ["tick", *SIGNALS]
    return counts


def _bag_topic_counts_with_mcap(bag_dir):
    (mcap_file,) = list(bag_dir.glob("*.mcap"))
    counts = {}
    with mcap_file.open("rb") as stream:
        reader = make_reader(stream)
        for _schema, channel, _message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def test_run_records_a_complete_bag_that_standard_readers_open(tmp_path):
    scenario = load_scenario("guan2008-sine")
    result = run_bench(scenario, "asmc", tmp_path / "run", duration_s=1.5, progress=lambda _t: None)
    out = result.out_dir
    assert out == tmp_path / "run" and not (tmp_path / ".run.partial").exists()
    assert (out / "bag" / "metadata.yaml").exists()
    for reader in (_bag_topic_counts_with_rosbags, _bag_topic_counts_with_mcap):
        counts = reader(out / "bag")
        assert counts["/bench/state"] == 1500, reader.__name__
        assert counts["/bench/command"] == 1500, reader.__name__
        assert counts["/bench/reference"] == 1500 and counts["/clock"] == 1500 // CLOCK_EVERY_TICKS
        assert counts["/bench/plant_info"] == 1 and counts["/bench/controller_info"] == 1
        assert counts["/bench/truth"] == 1500, reader.__name__
    metrics = result.metrics
    # scored on the truth, with the error as the instruments read it and their floor beside it
    assert metrics["scored_on"] == "truth"
    assert set(metrics["measured"]) >= {"max_abs_error_m", "steady_state_band_m"}
    assert set(metrics["measurement"]) >= {"error_rms_m", "floor_m"}  # (null here: the 1.5 s run ends the window)
    assert metrics["scenario"] == "guan2008-sine" and metrics["controller"] == "asmc"
    assert metrics["state_messages"] == 1500 and metrics["command_messages"] == 1500
    assert metrics["ticks_missing"] == 0 and metrics["commands_missing"] == 0
    assert metrics["recording_complete"] is True
    assert metrics["estimates_inside_bounds"] is True
    assert metrics["window_s"] == [1.5, 1.5]  # the 2-12 s window cut to a 1.5 s run
    for name in ("position", "error", "command", "pressures", "estimates"):
        assert (out / "plots" / f"{name}.png").stat().st_size > 10_000
    # Lockstep over ROS is the in-process simulation, bit for bit.
    from eh_bench.bag.bagio import read_bench_bag
    from eh_bench.bench.inprocess import simulate

    recording = read_bench_bag(out / "bag")
    reference = simulate(scenario, "asmc", duration_s=1.5)
    assert np.array_equal(recording.state.values, reference.state)
    assert np.array_equal(recording.command.values[:, 0], reference.command)


def test_two_benches_at_once_do_not_hear_each_other(tmp_path):
    scenario = load_scenario("guan2008-sine")
    results, errors = {}, []

    def run(name, seed, duration):
        try:
            results[name] = run_bench(scenario, "asmc-noadapt" if seed == 11 else "asmc",
                                      tmp_path / name, duration_s=duration, seed=seed,
                                      progress=lambda _t: None)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=run, args=("a", 11, 1.0)),
               threading.Thread(target=run, args=("b", 22, 1.2))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(300)
    assert not errors, errors
    a, b = results["a"].metrics, results["b"].metrics
    # Each bag holds exactly its own run: its own length, controller and seed, no extra ticks.
    assert (a["state_messages"], b["state_messages"]) == (1000, 1200)
    assert (a["command_messages"], b["command_messages"]) == (1000, 1200)
    assert not any(a["duplicated_ticks"].values()) and not any(b["duplicated_ticks"].values())
    assert (a["controller"], b["controller"]) == ("asmc-noadapt", "asmc")
    counts_a = _bag_topic_counts_with_mcap(results["a"].bag_dir)
    assert counts_a["/bench/plant_info"] == 1 and counts_a["/bench/controller_info"] == 1


def _payloads_by_topic(bag_dir, topics_wanted):
    (mcap_file,) = list(bag_dir.glob("*.mcap"))
    payloads = {topic: [] for topic in topics_wanted}
    with mcap_file.open("rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages(log_time_order=False):
            if channel.topic in payloads:
                payloads[channel.topic].append(message.data)
    return payloads


def test_lockstep_twice_with_one_seed_records_the_same_bytes(tmp_path):
    """The per-tick messages of the loop are built as CDR bytes with zero padding, so two
    lockstep runs with one seed record byte-identical states, commands, references and
    estimates (timing and receive times are wall-clock, and differ)."""
    scenario = load_scenario("guan2008-sine")
    wanted = ("/bench/state", "/bench/command", "/bench/reference", "/bench/estimates", "/clock")
    runs = [
        run_bench(scenario, "asmc", tmp_path / name, duration_s=1.0, seed=7, progress=lambda _t: None)
        for name in ("a", "b")
    ]
    first, second = (_payloads_by_topic(run.bag_dir, wanted) for run in runs)
    for topic in wanted:
        expected = 1000 // CLOCK_EVERY_TICKS if topic == "/clock" else 1000
        assert len(first[topic]) == expected, topic
        # recorded in arrival order, which is tick order for one publisher
        assert first[topic] == second[topic], topic


@contextmanager
def recorded_bench(tmp_path, ros_domain_id, duration_s):
    """Recorder, controller and plant as the runner starts them; yields the processes and
    the bag path once the plant has started."""
    plant_file, controller_file = _parameter_files(tmp_path, duration_s, seed=1, recorder=True)
    bag = tmp_path / "bag"
    with node_processes(
        [
            ("recorder", "eh_msgs_util.recorder_node", ["-p", f"output_dir:={bag}"]),
            ("controller", "eh_controllers.controller_node", ["--params-file", str(controller_file)]),
            ("plant", "eh_plant_sim.plant_node", ["--params-file", str(plant_file)]),
        ],
        tmp_path, ros_domain_id,
    ) as procs:
        deadline = time.monotonic() + 60
        while "starting at tick 0" not in procs["plant"].output() and time.monotonic() < deadline:
            time.sleep(0.05)
        yield procs, bag


def test_lockstep_waits_for_a_stalled_recorder_instead_of_losing_messages(tmp_path, ros_domain_id):
    """SIGSTOP the recorder for longer than the topics' history lasts: nothing may be lost."""
    from eh_bench.bag.bagio import read_bench_bag

    with recorded_bench(tmp_path, ros_domain_id, 3.0) as (procs, bag):
        recorder, plant = procs["recorder"], procs["plant"]
        time.sleep(0.3)
        recorder.popen.send_signal(signal.SIGSTOP)
        time.sleep(2.5)  # at full speed the plant would be well over 1000 ticks ahead by now
        recorder.popen.send_signal(signal.SIGCONT)
        assert plant.popen.wait(120) == 0, plant.output()
        assert recorder.popen.wait(60) == 0, recorder.output()
    recording = read_bench_bag(bag)
    assert len(recording.state.ticks) == 3000
    assert np.array_equal(recording.state.ticks, np.arange(3000))
    assert np.array_equal(recording.command.ticks, np.arange(3000))


@pytest.mark.parametrize("stop_signal", ["SIGINT", "SIGTERM"])
def test_recorder_stopped_mid_run_leaves_a_complete_readable_bag(tmp_path, ros_domain_id, stop_signal):
    with recorded_bench(tmp_path, ros_domain_id, 0.0) as (procs, bag):
        recorder = procs["recorder"]
        time.sleep(2.0)
        recorder.popen.send_signal(getattr(signal, stop_signal))
        assert recorder.popen.wait(30) == 0, recorder.output()
        log = recorder.output()
    assert "Traceback" not in log and "bag closed" in log
    assert (bag / "metadata.yaml").exists()
    rosbags_counts = _bag_topic_counts_with_rosbags(bag)
    assert rosbags_counts == _bag_topic_counts_with_mcap(bag)
    assert rosbags_counts["/bench/plant_info"] == 1
    # Complete up to the moment it stopped: every tick from 0 to the last one it got.
    from eh_bench.bag.bagio import read_bench_bag

    ticks = read_bench_bag(bag).state.ticks
    assert ticks.size == rosbags_counts["/bench/state"] > 0
    assert np.array_equal(ticks, np.arange(ticks.size))


@contextmanager
def _recorder_and_controller(tmp_path, ros_domain_id, bag, controller_file, matched, recorder_args=()):
    """Recorder and controller processes, yielded once each ``(publisher, n)`` of ``matched`` has n subscribers."""
    with node_processes([
        ("recorder", "eh_msgs_util.recorder_node", ["-p", f"output_dir:={bag}", *recorder_args]),
        ("controller", "eh_controllers.controller_node", ["--params-file", str(controller_file)]),
    ], tmp_path, ros_domain_id) as procs:
        deadline = time.monotonic() + 60
        while any(publisher.get_subscription_count() < n for publisher, n in matched):
            assert time.monotonic() < deadline, "the recorder and the controller did not subscribe"
            time.sleep(0.05)
        yield procs


def _run_the_plant(procs, tmp_path, ros_domain_id, plant_file, while_running=lambda procs: None) -> dict:
    """The plant beside ``procs`` until plant, recorder and controller have ended (each with 0); every log."""
    with node_processes([("plant", "eh_plant_sim.plant_node", ["--params-file", str(plant_file)])],
                        tmp_path, ros_domain_id) as plant:
        procs.update(plant)
        while_running(procs)
        assert procs["plant"].popen.wait(120) == 0, procs["plant"].output()
        assert procs["recorder"].popen.wait(60) == 0, procs["recorder"].output()
        assert procs["controller"].popen.wait(30) == 0, procs["controller"].output()
        return {name: process.output() for name, process in procs.items()}


#: What any node on the domain may put on the bench's latched description topics.
HOSTILE_DESCRIPTIONS = {  # and what the recorder logs for each on bench/run_status
    "[" * 100_000 + "]" * 100_000: "run status: JSON nested deeper than 64 levels",
    '{"duration_s": ' * 5_000: "run status: JSON nested deeper than 64 levels",
    "[1, 2]": "run status is not a JSON object: '[1, 2]'",
    '"finished"': "run status is not a JSON object: '\"finished\"'",
    "not json": "run status: not valid JSON (Expecting value at offset 0): 'not json'",
    '{"state": "finished"}': "run status is 'finished' but names no last_tick: '{\"state\": \"finished\"}'",
}


def test_hostile_descriptions_on_the_latched_topics_are_survived_and_the_run_is_recorded_whole(tmp_path,
                                                                                                ros_domain_id):
    """Deeply nested JSON (json.loads would raise RecursionError), a list, a bare string and non-JSON on
    bench/run_info and bench/run_status, sent to the recorder and the controller before the run: both
    refuse them and carry on, and the bag holds every tick."""
    from std_msgs.msg import String

    from eh_bench.bag.bagio import read_bench_bag

    plant_file, controller_file = _parameter_files(tmp_path, 2.0, seed=1, recorder=True)
    bag = tmp_path / "bag"
    rclpy.init()
    node = rclpy.create_node("hostile_publisher")
    info, status = (node.create_publisher(String, topic, qos.LATCHED_QOS) for topic in (topics.RUN_INFO,
                                                                                          topics.RUN_STATUS))
    try:
        with _recorder_and_controller(tmp_path, ros_domain_id, bag, controller_file,
                                      [(status, 2), (info, 1)]) as procs:
            deadline = time.monotonic() + 60
            # one at a time: a latched topic's readers keep one message
            for text, refusal in HOSTILE_DESCRIPTIONS.items():
                count = procs["recorder"].output().count(refusal)
                info.publish(String(data=text))
                status.publish(String(data=text))
                while procs["recorder"].output().count(refusal) == count:
                    assert time.monotonic() < deadline, procs["recorder"].output()
                    time.sleep(0.05)
            logs = _run_the_plant(procs, tmp_path, ros_domain_id, plant_file)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    for name, log in logs.items():
        assert "Traceback" not in log and "RecursionError" not in log, f"{name}:\n{log}"
    recording = read_bench_bag(bag)
    assert np.array_equal(recording.state.ticks, np.arange(2000))
    assert np.array_equal(recording.command.ticks, np.arange(2000))


def test_a_run_status_from_anyone_saying_finished_mid_run_ends_neither_the_recording_nor_the_controller(
        tmp_path, ros_domain_id):
    """Any node may publish on bench/run_status; only the plant publishes states. A stray "finished"
    while states come (with an old recorder: the bag closed at once and the rest of the run was lost;
    with an old controller: it stopped answering) is outlasted, said once, and the bag holds every tick."""
    from std_msgs.msg import String

    from eh_bench.bag.bagio import read_bench_bag

    duration_s = 4.0
    ticks = round(duration_s * 1000)
    plant_file, controller_file = _parameter_files(tmp_path, duration_s, seed=2, recorder=True)
    bag = tmp_path / "bag"
    rclpy.init()
    node = rclpy.create_node("spoofing_publisher")
    status = node.create_publisher(String, topics.RUN_STATUS, qos.LATCHED_QOS)
    def say_finished_mid_run(procs):
        deadline = time.monotonic() + 60
        while "starting at tick 0" not in procs["plant"].output():
            assert time.monotonic() < deadline and procs["plant"].popen.poll() is None, procs["plant"].output()
            time.sleep(0.02)
        time.sleep(0.2)  # answered states: the controller takes a status from now on
        status.publish(String(data='{"state": "finished", "last_tick": 5}'))

    try:
        # matched with both first: the status reaches them when it is sent
        with _recorder_and_controller(tmp_path, ros_domain_id, bag, controller_file, [(status, 2)]) as procs:
            logs = _run_the_plant(procs, tmp_path, ros_domain_id, plant_file, say_finished_mid_run)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    assert "says the run is 'finished' after tick 5, but states keep coming; recording on" in logs["recorder"], \
        logs["recorder"]
    assert "says the run is 'finished' after tick 5, but states keep coming; answering on" in logs["controller"]
    recording = read_bench_bag(bag)
    assert np.array_equal(recording.state.ticks, np.arange(ticks))
    assert np.array_equal(recording.command.ticks, np.arange(ticks))
    assert recording.run_status["state"] == "finished" and recording.run_status["last_tick"] == ticks - 1


def test_a_run_status_saying_finished_before_the_run_does_not_close_a_recorder_started_first(
        tmp_path, ros_domain_id):
    """A recorder started before its plant (by launch, say) hears a latched "finished" from elsewhere
    (another run's plant still flushing, a stray `ros2 topic pub`). With an old recorder the bag closed,
    empty, after the grace time and the run that followed was lost; now it says so once and records
    the run whole."""
    from std_msgs.msg import String

    from eh_bench.bag.bagio import read_bench_bag

    duration_s = 1.0
    grace_s = 0.5
    plant_file, controller_file = _parameter_files(tmp_path, duration_s, seed=4, recorder=True)
    bag = tmp_path / "bag"
    rclpy.init()
    node = rclpy.create_node("elsewhere")
    status = node.create_publisher(String, topics.RUN_STATUS, qos.LATCHED_QOS)
    try:
        with _recorder_and_controller(tmp_path, ros_domain_id, bag, controller_file, [(status, 2)],
                                      recorder_args=["-p", f"finish_grace_s:={grace_s}"]) as procs:
            status.publish(String(data='{"state": "finished", "last_tick": 5}'))
            said = "says the run is 'finished' after tick 5, but no state has arrived; recording on"
            deadline = time.monotonic() + 30
            while said not in procs["recorder"].output():
                assert time.monotonic() < deadline, procs["recorder"].output()
                time.sleep(0.05)
            # past the grace time and the quiet time: an old recorder would have closed by now
            time.sleep(grace_s + 1.0)
            assert procs["recorder"].popen.poll() is None, procs["recorder"].output()
            logs = _run_the_plant(procs, tmp_path, ros_domain_id, plant_file)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    assert logs["recorder"].count(said) == 1, logs["recorder"]
    recording = read_bench_bag(bag)
    ticks = round(duration_s * 1000)
    assert np.array_equal(recording.state.ticks, np.arange(ticks))
    assert np.array_equal(recording.command.ticks, np.arange(ticks))
    assert recording.run_status["state"] == "finished" and recording.run_status["last_tick"] == ticks - 1
