"""The real-ROS way: each bench's plant preset and controller preset, as shipped,
started like ``ros2 run <pkg> <exe> --ros-args --params-file <preset>``, close the loop."""

import pytest

from eh_controllers.presets import PRESETS as CONTROLLER_PRESETS
from eh_plant_sim.presets import PRESETS as PLANT_PRESETS
from rosnodes import node_processes

pytestmark = pytest.mark.ros

BENCHES = [
    ("guan2008_nominal", "asmc_guan2008"),
    ("huang2008_rig", "fat_amssc_huang2008"),
    ("wang2022_rig", "absmc_dz_wang2022"),
    ("wang2022_rig", "pid_wang2022"),
]


def _run_presets(tmp_path, ros_domain_id, plant_preset, controller_preset, extra_args=()) -> str:
    """A 0.5 s bench of the two shipped presets with nothing else but ``extra_args``: the plant's log."""
    plant_args = [*extra_args, "--params-file", str(PLANT_PRESETS.path(plant_preset)), "-p", "duration_s:=0.5"]
    controller_args = [*extra_args, "--params-file", str(CONTROLLER_PRESETS.path(controller_preset)),
                       "-p", "use_sim_time:=true"]
    with node_processes(
        [("controller", "eh_controllers.controller_node", controller_args),
         ("plant", "eh_plant_sim.plant_node", plant_args)],
        tmp_path, ros_domain_id,
    ) as procs:
        code = procs["plant"].popen.wait(90)
        plant_log, controller_log = procs["plant"].output(), procs["controller"].output()
    assert code == 0, plant_log + controller_log
    assert "finished after 500 ticks" in plant_log
    assert "Traceback" not in plant_log + controller_log
    return plant_log


@pytest.mark.parametrize("plant_preset, controller_preset", BENCHES)
def test_shipped_presets_run_a_bench_with_no_other_parameters(tmp_path, ros_domain_id,
                                                              plant_preset, controller_preset):
    _run_presets(tmp_path, ros_domain_id, plant_preset, controller_preset)


def test_shipped_presets_apply_under_a_namespace(tmp_path, ros_domain_id):
    """The presets' /**/plant and /**/controller keys reach namespaced nodes (as bench.launch.py namespace:=...)."""
    plant_log = _run_presets(tmp_path, ros_domain_id, "huang2008_rig", "fat_amssc_huang2008",
                             extra_args=["-r", "__ns:=/rig1"])
    # The pneumatic preset, not the plant node's default bench: the file applied under /rig1.
    assert "pneumatic_cylinder" in plant_log, plant_log


def test_two_namespaced_benches_on_one_domain_keep_their_own_clocks(tmp_path, ros_domain_id):
    """Two benches in /rig1 and /rig2 on one domain, remapped as the launch files remap them
    (``/clock:=clock``): each plant's clock is its namespace's, nothing is on /clock, each controller
    follows its own (sim time reads the remapped topic), and neither bench takes the other for a
    second publisher. (Without the remapping both plants publish on /clock, and each controller's
    sim time and each recorder's bag hold both benches' times.)"""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from eh_msgs_util import qos
    from rosnodes import spin_until

    def logs_of(procs):
        return {name: process.output() for name, process in procs.items()}

    rclpy.init()
    probe = rclpy.create_node("clock_probe")
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    heard = {topic: [] for topic in ("/clock", "/rig1/clock", "/rig2/clock")}
    for topic, times in heard.items():
        probe.create_subscription(Clock, topic, lambda m, times=times: times.append(
            m.clock.sec * 1_000_000_000 + m.clock.nanosec), qos.CLOCK_QOS)

    def subscribe_to_the_states():
        # each plant waits for two of these beside its controller: the test's gate to the start
        for rig in ("rig1", "rig2"):
            probe.create_subscription(JointState, f"/{rig}/bench/state", lambda _m: None, qos.SIGNAL_QOS)

    subscribe_to_the_states()
    specs = []
    for rig in ("rig1", "rig2"):
        remapped = ["-r", f"__ns:=/{rig}", "-r", "/clock:=clock"]
        specs += [
            (f"controller_{rig}", "eh_controllers.controller_node",
             [*remapped, "--params-file", str(CONTROLLER_PRESETS.path("asmc_guan2008")), "-p", "use_sim_time:=true"]),
            (f"plant_{rig}", "eh_plant_sim.plant_node",
             [*remapped, "--params-file", str(PLANT_PRESETS.path("guan2008_nominal")), "-p", "duration_s:=0.5",
              "-p", "wait_for_state_subscribers:=3"]),
        ]
    try:
        with node_processes(specs, tmp_path, ros_domain_id) as procs:
            def subscribers(topic):
                return sorted(f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                              for i in probe.get_subscriptions_info_by_topic(topic))
            # sim time: each controller's time source reads its own bench's clock, and nobody /clock
            assert spin_until(executor, lambda: "/rig1/controller" in subscribers("/rig1/clock")
                              and "/rig2/controller" in subscribers("/rig2/clock"), 30), logs_of(procs)
            assert subscribers("/clock") == ["/clock_probe"]
            subscribe_to_the_states()  # the plants start, the probe long matched on their clocks
            for rig in ("rig1", "rig2"):
                assert procs[f"plant_{rig}"].popen.wait(90) == 0, procs[f"plant_{rig}"].output()
            spin_until(executor, lambda: all(len(heard[t]) >= 50 for t in ("/rig1/clock", "/rig2/clock")), 10)
            logs = logs_of(procs)
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown()
    assert heard["/clock"] == []
    for topic in ("/rig1/clock", "/rig2/clock"):
        times = heard[topic]
        assert len(times) == 50 and times == sorted(set(times)), (topic, times[:5])  # one plant's, every 10 ms
    for name, log in logs.items():
        assert "publishers (" not in log and "Traceback" not in log, f"{name}:\n{log}"
        if name.startswith("plant"):
            assert "finished after 500 ticks" in log, log
