"""Scenario events (eh_plant_sim.events): parsing, validation, the schedule, in-process runs."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import eh_bench.bench
from eh_bench.bench.inprocess import simulate
from eh_bench.bench.scenarios import Scenario, ScenarioError, load_scenario
from eh_plant_sim.events import (
    RECORD_KEYS,
    Event,
    EventError,
    EventScheduler,
    events_from_json,
    events_to_json,
    parse_events,
    parse_scenario_events,
)
from eh_plant_sim.faults import FaultLayer
from eh_plant_sim.models.valve_cylinder import ValveCylinderModel, ValveCylinderParams

DT = 1e-3

BRIEF_EXAMPLE = """
- {time_s: 4.0, set: {external_force_n: 500.0}}
- {time_s: 6.0, set: {volume_1_m3: 3.3e-4, volume_2_m3: 3.6e-4}}
- {time_s: 7.0, set: {supply_pressure_pa: 5.0e+6}}
- {time_s: 8.0, fault: sensor_stuck, signal: p1_pa}
- {time_s: 9.0, fault: sensor_dropout, signal: x_m, duration_s: 0.05}
- {time_s: 10.0, fault: command_offset, value: 0.2}
- {time_s: 11.0, fault: actuator_stuck, duration_s: 0.1}
- {time_s: 12.0, clear: all}
"""


def nominal_layer(**overrides) -> FaultLayer:
    """The paper's values (the parameter class's defaults): these tests state what they change from."""
    return FaultLayer(ValveCylinderModel(ValveCylinderParams.from_mapping(overrides)))


def drive(layer, scheduler, n, command=0.5, start=0):
    """The tick order of both paths: events due at t_k, measure, step. Returns readings, records."""
    readings, records = [], []
    for k in range(start, start + n):
        records.extend(scheduler.due(k, k * DT))
        readings.append(layer.measure())
        layer.step(command, DT)
    return np.array(readings), records


# ----------------------------------------------------------------------------- parsing
def test_the_documented_example_parses():
    events = parse_scenario_events(yaml.safe_load(BRIEF_EXAMPLE), "valve_cylinder", 12.0)
    assert [e.time_s for e in events] == [4.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0]
    assert events[1] == Event(6.0, "set", value={"volume_1_m3": 3.3e-4, "volume_2_m3": 3.6e-4}, index=1)
    assert events[3] == Event(8.0, "fault", "sensor_stuck", "p1_pa", None, None, 3)
    assert events[4] == Event(9.0, "fault", "sensor_dropout", "x_m", None, 0.05, 4)
    assert events[5] == Event(10.0, "fault", "command_offset", None, 0.2, None, 5)
    assert events[7] == Event(12.0, "clear", "all", index=7)


def test_the_manual_example_parses_and_runs(repo_root):
    """The events block of docs/faults.md is valid and runs on the valve bench."""
    text = (repo_root / "docs" / "faults.md").read_text()
    block = text.split("```yaml\n", 1)[1].split("```", 1)[0]
    items = yaml.safe_load(block)["events"]
    events = parse_scenario_events(items, "valve_cylinder", 12.0)
    assert len(events) == 11
    # at 1/1000 of the times: the same sequence within 12 ms of a run
    fast = [dataclasses.replace(e, time_s=e.time_s / 1000.0,
                                duration_s=None if e.duration_s is None else e.duration_s / 1000.0)
            for e in events]
    layer = nominal_layer()
    scheduler = EventScheduler(fast, layer)
    _, records = drive(layer, scheduler, 14)
    assert scheduler.pending() == () and layer.active_faults() == {}
    assert {r["kind"] for r in records} >= {"sensor_stuck", "sensor_dropout", "sensor_noise", "command_offset",
                                            "actuator_stuck", "command_limit"}


def test_events_are_sorted_by_time_keeping_the_order_of_equal_times():
    events = parse_events([
        {"time_s": 2.0, "clear": "all"},
        {"time_s": 1.0, "fault": "command_offset", "value": 0.1},
        {"time_s": 1.0, "fault": "command_offset", "value": 0.2},
    ])
    assert [(e.time_s, e.index) for e in events] == [(1.0, 1), (1.0, 2), (2.0, 0)]


@pytest.mark.parametrize("item, message", [
    ({"time_s": 1.0, "set": {"mass_kg": 1.0}, "sgnal": "x_m"},
     r"events\[2\]: unknown field\(s\) 'sgnal' \(did you mean 'signal'\?\)"),
    ({"time_s": 1.0, "fault": "sensor_stuk", "signal": "x_m"},
     r"events\[2\]: field 'fault': unknown fault kind 'sensor_stuk' \(did you mean 'sensor_stuck'\?\)"),
    ({"time_s": -0.5, "clear": "all"}, r"events\[2\]: field 'time_s' must be >= 0"),
    ({"time_s": "soon", "clear": "all"}, r"events\[2\]: field 'time_s' must be a finite number"),
    ({"clear": "all"}, r"events\[2\]: field 'time_s' is missing"),
    ({"time_s": 13.0, "clear": "all"}, r"events\[2\]: field 'time_s' = 13 is after the run's end"),
    ({"time_s": 1.0, "set": {"volume_1": 3e-4}},
     r"events\[2\]: field 'set': unknown parameter name\(s\) for ValveCylinderParams: 'volume_1' "
     r"\(did you mean 'volume_1_m3'\?\)"),
    ({"time_s": 1.0, "set": {"bulk_modulus_pa": -1.0}},
     r"events\[2\]: field 'set': parameter 'bulk_modulus_pa' = -1.0 out of range: allowed 0 < bulk_modulus_pa"),
    ({"time_s": 1.0, "set": {"supply_pressure_pa": "5.0e6"}},
     r"events\[2\]: field 'set': parameter 'supply_pressure_pa': expected a number.*YAML reads '5.0e6' as a "
     r"string: write 5.000000e\+06"),
    ({"time_s": 1.0, "set": {"seed": 3}}, r"events\[2\]: field 'set': parameter 'seed' acts only at reset"),
    ({"time_s": 1.0, "set": {}}, r"events\[2\]: field 'set' must be a non-empty mapping"),
    ({"time_s": 1.0, "set": {"mass_kg": 50.0}, "duration_s": 1.0},
     r"events\[2\]: field 'duration_s' does not go with 'set'"),
    ({"time_s": 1.0}, r"events\[2\]: needs exactly one of the fields 'set', 'fault', 'clear', got none"),
    ({"time_s": 1.0, "clear": "all", "fault": "sensor_stuck"}, r"got 'fault', 'clear'"),
    ({"time_s": 1.0, "fault": "sensor_stuck"}, r"events\[2\]: field 'signal' is missing"),
    ({"time_s": 1.0, "fault": "sensor_stuck", "signal": "x"},
     r"events\[2\]: field 'signal': 'x' is not a signal.*this bench's signals: x_m, v_m_s"),
    ({"time_s": 1.0, "fault": "command_offset", "signal": "x_m", "value": 1.0},
     r"events\[2\]: field 'signal': 'command_offset' acts on the command"),
    ({"time_s": 1.0, "fault": "command_offset"}, r"events\[2\]: field 'value': fault 'command_offset' needs a value"),
    ({"time_s": 1.0, "fault": "sensor_dropout", "signal": "x_m", "value": 0.0},
     r"events\[2\]: field 'value': fault 'sensor_dropout' takes no value"),
    ({"time_s": 1.0, "fault": "sensor_dropout", "signal": "x_m", "duration_s": 0.0},
     r"events\[2\]: field 'duration_s' must be > 0"),
    ({"time_s": 1.0, "clear": "everything"}, r"events\[2\]: field 'clear': unknown fault kind 'everything'"),
    ({"time_s": 1.0, "clear": "all", "signal": "x_m"}, r"events\[2\]: field 'signal' does not go with 'clear'"),
    ({"time_s": 1.0, "clear": "command_offset", "value": 1.0}, r"field 'value' does not go with 'clear'"),
    ("load step", r"events\[2\]: expected a mapping"),
])
def test_invalid_events_name_the_event_and_the_field(item, message):
    items = [{"time_s": 0.5, "clear": "all"}, {"time_s": 0.7, "clear": "all"}, item]
    with pytest.raises(EventError, match=message):
        parse_scenario_events(items, "valve_cylinder", 12.0)


def test_events_must_be_a_list():
    with pytest.raises(EventError, match=r"expected a list of events"):
        parse_scenario_events({"time_s": 1.0, "clear": "all"}, "valve_cylinder")


def test_json_round_trip():
    events = parse_scenario_events(yaml.safe_load(BRIEF_EXAMPLE), "valve_cylinder", 12.0)
    text = events_to_json(events)
    assert events_from_json(text) == events
    with pytest.raises(EventError, match="not valid JSON"):
        events_from_json("[{time_s")
    # the plant's events parameter is user input: a nesting json.loads would recurse on is refused first
    with pytest.raises(EventError, match="events: JSON nested deeper than 64 levels"):
        events_from_json("[" * 100_000 + "]" * 100_000)


# --------------------------------------------------------------------------- the schedule
def test_events_apply_at_the_first_tick_at_or_after_their_time():
    layer = nominal_layer()
    scheduler = EventScheduler([
        {"time_s": 0.0035, "set": {"external_force_n": 200.0}},   # between ticks: tick 4
        {"time_s": 0.007, "set": {"bulk_modulus_pa": 5.0e8}},     # on a tick (float k*dt): tick 7
    ], layer)
    seen = []
    for k in range(10):
        records = scheduler.due(k, k * DT)
        seen.append((k, layer.params.external_force_n, layer.params.bulk_modulus_pa, len(records)))
        layer.measure()
        layer.step(0.0, DT)
    assert [s[1] for s in seen] == [0.0] * 4 + [200.0] * 6
    assert [s[2] for s in seen] == [7.0e8] * 7 + [5.0e8] * 3
    assert [k for k, *_, n in seen if n] == [4, 7]
    assert scheduler.pending() == ()
    assert [r["tick"] for r in scheduler.history] == [4, 7]


def test_a_tick_time_a_rounding_error_early_still_takes_the_event():
    layer = nominal_layer()
    scheduler = EventScheduler([{"time_s": 0.3, "set": {"mass_kg": 120.0}}], layer)
    assert scheduler.due(299, 0.299) == []
    assert len(scheduler.due(300, 0.1 * 3 - 1e-12)) == 1   # 1 ns tolerance
    assert layer.params.mass_kg == 120.0


def test_records_say_what_changed_and_are_json():
    layer = nominal_layer()
    items = yaml.safe_load(BRIEF_EXAMPLE)
    for item in items:  # the same sequence, in ms instead of s
        item["time_s"] = item["time_s"] / 1000.0
        if "duration_s" in item:
            item["duration_s"] = item["duration_s"] / 100.0   # 0.5 ms and 1 ms
    scheduler = EventScheduler(items, layer)
    _, records = drive(layer, scheduler, 15)
    for r in records:
        assert tuple(r) == RECORD_KEYS
    json.dumps(records, allow_nan=False)
    brief = [(r["tick"], r["action"], r["kind"], r["target"], r["reason"]) for r in records]
    assert brief == [
        (4, "set", None, "external_force_n", "event"),
        (6, "set", None, "volume_1_m3", "event"),
        (6, "set", None, "volume_2_m3", "event"),
        (7, "set", None, "supply_pressure_pa", "event"),
        (8, "fault", "sensor_stuck", "p1_pa", "event"),
        (9, "fault", "sensor_dropout", "x_m", "event"),
        (10, "clear", "sensor_dropout", "x_m", "duration"),   # 0.5 ms: at least one tick
        (10, "fault", "command_offset", "valve_voltage_V", "event"),
        (11, "fault", "actuator_stuck", "valve_voltage_V", "event"),
        (12, "clear", "actuator_stuck", "valve_voltage_V", "duration"),
        (12, "clear", "sensor_stuck", "p1_pa", "event"),
        (12, "clear", "command_offset", "valve_voltage_V", "event"),
    ]
    by = {(r["tick"], r["target"], r["action"]): r for r in records}
    assert by[(4, "external_force_n", "set")]["value"] == 500.0
    assert by[(4, "external_force_n", "set")]["previous"] == 0.0
    assert by[(7, "supply_pressure_pa", "set")]["previous"] == 6.0e6
    assert by[(7, "supply_pressure_pa", "set")]["time_s"] == pytest.approx(0.007)
    stuck = by[(8, "p1_pa", "fault")]["value"]
    assert stuck > 1e6  # the last reading of p1 before the fault
    assert by[(12, "p1_pa", "clear")]["previous"] == stuck
    assert by[(10, "x_m", "clear")]["event"] == 4 and by[(10, "x_m", "clear")]["duration_s"] == 0.0005
    assert by[(11, "valve_voltage_V", "fault")]["value"] == pytest.approx(0.7)  # 0.5 V + 0.2 V offset
    assert layer.active_faults() == {}


def test_duration_faults_clear_themselves_after_their_duration():
    layer = nominal_layer()
    scheduler = EventScheduler([{"time_s": 0.010, "fault": "sensor_dropout", "signal": "x_m",
                                 "duration_s": 0.005}], layer)
    readings, records = drive(layer, scheduler, 25)
    nan_ticks = [k for k in range(25) if math.isnan(readings[k, 0])]
    assert nan_ticks == [10, 11, 12, 13, 14]
    assert [(r["tick"], r["action"]) for r in records] == [(10, "fault"), (15, "clear")]
    assert np.isfinite(readings[:, 1:]).all()


def test_a_fault_replaced_meanwhile_outlives_the_first_timer():
    layer = nominal_layer()
    scheduler = EventScheduler([
        {"time_s": 0.002, "fault": "command_offset", "value": 0.1, "duration_s": 0.005},
        {"time_s": 0.004, "fault": "command_offset", "value": 0.3},
    ], layer)
    _, records = drive(layer, scheduler, 20)
    assert layer.active_faults() == {"command_offset": {"valve_voltage_V": 0.3}}
    assert [r["action"] for r in records] == ["fault", "fault"]
    assert records[1]["previous"] == 0.1


def test_clear_with_nothing_active_still_leaves_a_record():
    layer = nominal_layer()
    scheduler = EventScheduler([{"time_s": 0.0, "clear": "sensor_stuck", "signal": "x_m"}], layer)
    [record] = scheduler.due(0, 0.0)
    assert (record["action"], record["kind"], record["target"], record["previous"]) == (
        "clear", "sensor_stuck", "x_m", None)


def test_parameter_sequence_is_validated_before_the_run():
    layer = nominal_layer()
    # each alone is valid; together the supply cannot hold the load (Ps - Pr) A < F
    items = [{"time_s": 1.0, "set": {"external_force_n": 4000.0}},
             {"time_s": 2.0, "set": {"supply_pressure_pa": 4.0e6}}]
    with pytest.raises(EventError, match=r"events\[1\] \(time_s 2\): parameters 'external_force_n'"):
        EventScheduler(items, layer)
    assert layer.params.external_force_n == 0.0  # nothing applied
    EventScheduler(items[:1], layer)


def test_schedule_checks_the_plant_it_drives():
    bare = ValveCylinderModel()
    with pytest.raises(EventError, match=r"need the plant wrapped in a FaultLayer"):
        EventScheduler([{"time_s": 1.0, "fault": "command_offset", "value": 0.1}], bare)
    EventScheduler([{"time_s": 1.0, "set": {"mass_kg": 120.0}}], bare)  # parameters alone: fine
    with pytest.raises(EventError, match=r"events\[0\]: field 'signal': 'pa_pa' is not a signal"):
        EventScheduler([{"time_s": 1.0, "fault": "sensor_stuck", "signal": "pa_pa"}], nominal_layer())


def test_events_added_during_the_run():
    layer = nominal_layer()
    scheduler = EventScheduler([], layer)
    assert scheduler.due(0, 0.0) == []
    scheduler.add({"time_s": 0.0, "fault": "sensor_bias", "signal": "x_m", "value": 0.01})  # "now"
    [record] = scheduler.due(1, 0.001)
    assert record["tick"] == 1 and record["event"] is None
    assert layer.active_faults() == {"sensor_bias": {"x_m": 0.01}}
    with pytest.raises(EventError, match=r"'mass'"):
        scheduler.add({"time_s": 0.002, "set": {"mass": 3.0}})


# ----------------------------------------------------------------- no NaN in the plant
SET_RANGES = {
    "external_force_n": (-1500.0, 1500.0),    # always below the lowest supply's stall force
    "supply_pressure_pa": (2.0e6, 9.0e6),
    "bulk_modulus_pa": (2.0e8, 1.5e9),
    "volume_1_m3": (1.4e-4, 6.0e-4),
    "volume_2_m3": (1.4e-4, 6.0e-4),
    "mass_kg": (30.0, 300.0),
    "valve_bandwidth_hz": (20.0, 300.0),
    "coulomb_friction_n": (1.0, 60.0),        # at most the preset's breakaway (static_friction_n >= it)
    "static_friction_n": (60.0, 200.0),
    "viscous_friction_n_s_m": (0.0, 3000.0),
    "pressure_noise_std_pa": (0.0, 2.0e4),
}
SIGNALS = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")


def random_events(rng, n_events, horizon_s):
    items = []
    for _ in range(n_events):
        t = float(rng.uniform(0.0, horizon_s))
        choice = rng.integers(0, 4)
        if choice == 0:
            names = rng.choice(list(SET_RANGES), size=int(rng.integers(1, 4)), replace=False)
            items.append({"time_s": t, "set": {str(n): float(rng.uniform(*SET_RANGES[n])) for n in names}})
        elif choice == 1:
            kind = str(rng.choice(["sensor_dropout", "sensor_stuck", "sensor_noise", "sensor_bias"]))
            item = {"time_s": t, "fault": kind, "signal": str(rng.choice(SIGNALS))}
            if kind in ("sensor_noise", "sensor_bias"):
                item["value"] = float(rng.uniform(0.0, 1e-3))
            if rng.random() < 0.5:
                item["duration_s"] = float(rng.uniform(1e-4, 0.05))
            items.append(item)
        elif choice == 2:
            kind = str(rng.choice(["command_offset", "command_limit", "actuator_stuck"]))
            item = {"time_s": t, "fault": kind}
            if kind == "command_offset":
                item["value"] = float(rng.uniform(-3.0, 3.0))
            elif kind == "command_limit":
                item["value"] = float(rng.uniform(0.1, 10.0))
            if rng.random() < 0.5:
                item["duration_s"] = float(rng.uniform(1e-4, 0.05))
            items.append(item)
        else:
            items.append({"time_s": t, "clear": "all"})
    return items


@pytest.mark.parametrize("seed", range(12))
def test_no_nan_in_the_plant_state_for_any_event_sequence(seed):
    """Random event sequences under a feedback loop that reads the (faulty) signals."""
    rng = np.random.default_rng(seed)
    layer = nominal_layer(seed=seed)
    scheduler = EventScheduler(random_events(rng, 12, 0.3), layer)
    for k in range(400):
        scheduler.due(k, k * DT)
        y = layer.measure()
        x = y[0]
        u = 200.0 * (0.02 * math.sin(8.0 * k * DT) - x)  # NaN when x drops out
        u = 0.0 if not math.isfinite(u) else min(max(u, -10.0), 10.0)  # the command guard
        layer.step(u, DT)
        st = layer.true_state()
        assert all(math.isfinite(v) for v in st.values()), (k, st)
        p = layer.params
        assert abs(st["x_m"]) <= p.stroke_m / 2.0
        assert p.cavitation_pressure_pa <= st["p1_pa"] <= p.supply_pressure_pa
        assert p.cavitation_pressure_pa <= st["p2_pa"] <= p.supply_pressure_pa
    assert scheduler.pending() == ()


# ------------------------------------------------------------------------- scenarios
def test_scenario_events_are_validated_at_load():
    path = Path(eh_bench.bench.__file__).parent / "scenarios" / "guan2008-sine-faults.yaml"
    data = yaml.safe_load(path.read_text())
    scenario = Scenario.from_mapping(data, source="x.yaml")
    assert [e.action for e in scenario.events] == ["set", "set", "set", "fault", "fault"]
    bad = dict(data, events=data["events"] + [{"time_s": 11.0, "fault": "sensor_stuck", "signal": "p3_pa"}])
    with pytest.raises(ScenarioError, match=r"x\.yaml: events\[5\]: field 'signal': 'p3_pa' is not a signal"):
        Scenario.from_mapping(bad, source="x.yaml")
    assert Scenario.from_mapping({k: v for k, v in data.items() if k != "events"}).events == ()


def test_faults_scenario_in_process_is_deterministic_and_applies_its_events():
    scenario = load_scenario("guan2008-sine-faults")
    assert scenario.default_controller == "asmc" and scenario.controllers == ("asmc", "asmc-noadapt")
    assert not scenario.targets
    duration = 9.6  # every event and the end of the stuck sensor
    a = simulate(scenario, "asmc", duration_s=duration)
    b = simulate(scenario, "asmc", duration_s=duration)
    assert np.array_equal(a.state, b.state, equal_nan=True)
    assert np.array_equal(a.command, b.command) and np.array_equal(a.estimates, b.estimates)
    assert a.events == b.events
    assert [(r["tick"], r["action"], r["target"]) for r in a.events] == [
        (3000, "set", "external_force_n"),
        (5000, "set", "supply_pressure_pa"),
        (6500, "set", "volume_1_m3"),
        (6500, "set", "volume_2_m3"),
        (8000, "fault", "p1_pa"),
        (8200, "clear", "p1_pa"),
        (9500, "fault", "valve_voltage_V"),
    ]
    assert np.isfinite(a.state).all()
    ps = a.column("ps_pa")
    # the supply reading follows the drop from its tick on, through the transducer's 250 Hz low-pass
    # (half the step in the first sample, which sees it as a ramp over its tick; all of it within a few)
    assert ps[4999] > 5.9e6 and ps[5000] < 5.55e6 and ps[5001] < 5.15e6 and ps[5004] < 5.01e6
    p1 = a.column("p1_pa")
    assert np.all(p1[8000:8200] == p1[7999]) and p1[8200] != p1[7999]  # frozen 0.2 s, then live again
    # transparent until the first event: the nominal scenario, tick for tick
    nominal = simulate(load_scenario("guan2008-sine"), "asmc", duration_s=3.05)
    assert np.array_equal(a.state[:3000], nominal.state[:3000])
    assert not np.array_equal(a.state[3000:3050], nominal.state[3000:3050])


# ------------------------------------------------------------ run-time injections (the inject parameter)
def test_an_injection_reads_the_forms_a_user_can_type():
    from eh_plant_sim.events import parse_injection

    assert parse_injection("fault=sensor_stuck signal=p1_pa duration_s=0.2") == {
        "fault": "sensor_stuck", "signal": "p1_pa", "duration_s": 0.2}
    assert parse_injection("fault=command_limit value=[-1,1]") == {"fault": "command_limit", "value": [-1, 1]}
    assert parse_injection('set={"supply_pressure_pa":5e6}') == {"set": {"supply_pressure_pa": 5e6}}
    assert parse_injection('{"fault": "sensor_stuck", "signal": "p1_pa"}') == {"fault": "sensor_stuck",
                                                                             "signal": "p1_pa"}


@pytest.mark.parametrize("text, message", [
    ("[" * 1000 + "]" * 1000, "nested deeper"),
    ('{"a": ' * 50 + "1" + "}" * 50, "nested deeper"),
    ("x" * 5000, "at most 4096"),
    ("sensor_stuck", "is not key=value"),
    ("fault=a fault=b", "given twice"),
    ('{"fault": [1, 2', "not a JSON object"),
    ("[1, 2]", "is not key=value"),
    ("", "empty"),
])
def test_a_hostile_injection_is_refused_with_its_reason_never_raised_past(text, message):
    from eh_plant_sim.events import EventError, parse_injection

    with pytest.raises(EventError, match=message):
        parse_injection(text)
