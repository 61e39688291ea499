"""`eh-bench benchmark`'s rows: the in-process row (one figure per bench, after a warm-up run), the
paced round trip of row 2, and the table that prints them.

Their figures are timings, so only their form and generous sanity bounds are asserted here.
"""

import pytest

from eh_bench.bench.scenarios import load_scenario, scenario_names
from eh_bench.benchmarks.benchmark import IN_PROCESS_REPEATS, in_process


def test_the_in_process_row_times_each_bench_once_with_its_scenarios_controller():
    rows = in_process(0.2)
    benches = {load_scenario(name).bench for name in scenario_names()}
    assert sorted(row["bench"] for row in rows) == sorted(benches)
    for row in rows:
        assert row["controller"] == load_scenario(row["scenario"]).default_controller
        assert row["repeats"] == IN_PROCESS_REPEATS >= 1
        assert row["simulated_s"] == 0.2
        assert 0.0 < row["wall_s"] < 60.0
        assert row["realtime_factor"] == pytest.approx(row["simulated_s"] / row["wall_s"])


@pytest.mark.ros
def test_the_paced_round_trip_answers_each_period_and_says_what_scheduling_it_got():
    """Row 2's floor of the bench's latency: a round trip a millisecond between two processes."""
    from eh_bench.benchmarks.benchmark import paced_round_trip

    row = paced_round_trip(1.0)
    assert row["round_trips"] == 1000
    assert row["answered"] >= 900  # generous: a loaded machine may lose a few to a stall
    assert 0.0 < row["latency"]["p50_us"] <= row["latency"]["p99_us"] < 1e6
    assert 0.0 <= row["late_share"] <= 1.0 and 0.0 <= row["missed_share"] <= 1.0
    assert row["scheduling"] == "SCHED_FIFO 50" or row["scheduling"].startswith("SCHED_OTHER (SCHED_FIFO refused")


def test_the_hosts_share_of_the_cpus_is_read_from_proc_stat_and_taken_over_an_interval():
    from eh_bench.benchmarks.benchmark import cpu_times, stolen_share

    assert stolen_share((10, 1000), (60, 2000)) == pytest.approx(0.05)
    assert stolen_share(None, (60, 2000)) is None and stolen_share((10, 1000), (10, 1000)) is None
    now = cpu_times()
    if now is not None:  # Linux
        stolen, total = now
        assert 0 <= stolen <= total


def test_the_table_prints_the_paced_round_trip_and_the_hosts_share_beside_the_bench():
    from eh_bench.benchmarks.benchmark import format_table

    timer = {"achieved_rate_hz": 1000.0, "period_error": {"p99_us": 50.0}, "scheduling": "SCHED_OTHER"}
    by_load = {"cpu_stalls": {"stalls_per_s": 0.0, "threshold_ms": 2.0, "stall_max_ms": 0.0},
               "bare_timer": timer, "bare_timer_fifo": timer,
               "bare_ping_pong": {"round_trips_per_s": 2000.0, "latency": {"p50_us": 400.0, "p99_us": 800.0}},
               "paced_round_trip": {"scheduling": "SCHED_FIFO 50", "latency": {"p50_us": 171.4, "p99_us": 290.0},
                                    "late_share": 0.001, "missed_share": 0.0},
               "realtime": {"FIFO, 3 processes": {
                   "achieved_rate_hz": 1000.0, "period_error": {"p99_us": 90.0}, "latency": {"p50_us": 250.0,
                                                                                             "p99_us": 400.0},
                   "late_share": 0.001, "missed_share": 0.0, "host_steal_share": 0.053,
                   "targets": {"met": False, "missed": ["latency p50"]}}},
               "host_steal_share": 0.0421, "bench_lockstep": {"realtime_factor": 2.0}, "in_process": []}
    table = format_table({"loads": [0], "by_load": {"0": by_load}, "scenario": "guan2008-sine", "seconds": 1.0,
                          "cores": 2, "load_average_before": [0.1], "wall_s": 10.0})
    assert ("| 2. round trip a ms the bench's way, no bench work (SCHED_FIFO 50) | 0 | latency p50 171 µs, "
            "p99 290 µs; late 0.10 %, missed 0.00 % |") in table
    assert "longest 0.0 ms; the host took 4.21 % of the CPUs' time over this load's rows |" in table
    assert "| FIFO, 3 processes | 0 | 1000.0 | 90 | 250 | 400 | 0.10 | 0.00 | 5.30 | missed: latency p50 |" in table
