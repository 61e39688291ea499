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
