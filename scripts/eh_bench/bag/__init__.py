"""Reading and scoring a bench bag.

``bagio`` reads a rosbag2 bag or a bare MCAP file into numpy tables (a
``BenchRecording``); ``metrics`` computes every figure of ``metrics.json`` from a
recording, with ``tracking_metrics``, ``effort_metrics``, ``timing_metrics``,
``step_metrics``, ``loop_timing`` and ``freqresp`` (the frequency response of a run
that holds an excitation) for its parts; ``progress`` follows a bag that a recorder
is still writing; ``untrusted_yaml`` reads YAML the bench did not write (a bag's
metadata, a scenario file).

May import: no other eh_bench subpackage, and nothing that needs ROS (of the workspace
packages only ``eh_msgs_util.bounded_json``, which imports no ROS either).
"""
