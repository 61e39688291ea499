"""The message contract: what crosses the topics, and what is refused."""

import math

import pytest
from std_msgs.msg import String

from eh_msgs_util import bounded_json
from eh_msgs_util.bounded_json import nesting_depth
from eh_msgs_util.contract import (
    ContractError,
    command_layout,
    decode_info,
    encode_info,
    reference_layout,
    state_layout,
)
from eh_msgs_util.tick_tracker import TickTracker
from eh_msgs_util.timebase import TICK_PERIOD_NS, ns_to_stamp, stamp_to_ns

VALVE_SIGNALS = ("x_m", "v_m_s", "a_m_s2", "p1_pa", "p2_pa", "ps_pa", "pr_pa")


def test_state_round_trip_keeps_tick_stamp_and_named_values():
    layout = state_layout(VALVE_SIGNALS)
    values = [0.01, -0.2, 3.0, 2.0e6, 1.5e6, 6.0e6, 0.0]
    msg = layout.encode(12345, 12345 * TICK_PERIOD_NS, values)
    assert list(msg.name) == ["tick", *VALVE_SIGNALS]
    assert msg.header.stamp.sec == 12 and msg.header.stamp.nanosec == 345_000_000
    sample = layout.decode(msg)
    assert sample.tick == 12345
    assert sample.stamp_ns == 12_345_000_000
    assert sample.values == tuple(values)


def test_stamps_are_exact_for_long_runs():
    tick = 10 * 24 * 3600 * 1000  # ten days of ticks
    assert stamp_to_ns(ns_to_stamp(tick * TICK_PERIOD_NS)) == tick * TICK_PERIOD_NS


@pytest.mark.parametrize(
    "mutate, complaint",
    [
        (lambda m: setattr(m, "name", ["tick", "x_m"]), "do not match"),
        (lambda m: setattr(m, "name", ["x_m", "tick"]), "do not match"),
        (lambda m: setattr(m, "position", [1.0]), "1 values in 'position' for 2 names"),
        (lambda m: setattr(m, "effort", [1.0]), "must be empty"),
        (lambda m: setattr(m, "position", [math.nan, 0.0]), "not a non-negative integer"),
        (lambda m: setattr(m, "position", [2.5, 0.0]), "not a non-negative integer"),
        (lambda m: setattr(m, "position", [-1.0, 0.0]), "not a non-negative integer"),
    ],
)
def test_command_not_matching_the_contract_is_rejected_with_the_reason(mutate, complaint):
    layout = command_layout("valve_voltage_V")
    msg = layout.encode(7, 7 * TICK_PERIOD_NS, [1.0])
    mutate(msg)
    with pytest.raises(ContractError, match="command: .*" + complaint.replace("(", r"\(").replace(")", r"\)")):
        layout.decode(msg)


def test_wrong_message_type_is_rejected():
    with pytest.raises(ContractError, match="expected sensor_msgs/JointState, got String"):
        reference_layout().decode(String(data="x"))


def test_non_finite_command_values_pass_the_contract_for_the_plant_to_guard():
    layout = command_layout("valve_voltage_V")
    sample = layout.decode(layout.encode(3, 3 * TICK_PERIOD_NS, [math.inf]))
    assert sample.values == (math.inf,)


def test_layout_refuses_reserved_and_duplicate_names():
    with pytest.raises(ValueError, match="reserved"):
        state_layout(("tick", "x_m"))
    with pytest.raises(ValueError, match="duplicate"):
        state_layout(("x_m", "x_m"))
    with pytest.raises(ValueError, match="2 values for 1 signals"):
        command_layout("u").encode(0, 0, [1.0, 2.0])


def test_info_is_a_json_object():
    info = {"bench": "valve_cylinder", "signal_names": list(VALVE_SIGNALS)}
    assert decode_info(encode_info(info)) == info
    with pytest.raises(ContractError, match="not valid JSON"):
        decode_info(String(data="{nope"))
    with pytest.raises(ContractError, match="must be an object"):
        decode_info(String(data="[1, 2]"))
    with pytest.raises(ValueError):
        encode_info({"x": math.nan})


def test_a_hostile_description_nested_beyond_the_bound_is_a_contract_error_not_a_recursion_error():
    """Latched descriptions come from any node on the domain: what a callback catches must be all it gets."""
    with pytest.raises(ContractError, match="nested deeper than 64"):
        decode_info(String(data="[" * 100_000 + "]" * 100_000))
    with pytest.raises(ContractError, match="nested deeper"):
        decode_info(String(data='{"a": ' * 65 + "1" + "}" * 65))
    # brackets inside strings are text, and a description at the bound is read
    assert decode_info(String(data='{"note": "' + "[" * 500 + '"}')) == {"note": "[" * 500}
    nested = '{"a": ' * 64 + "1" + "}" * 64
    assert decode_info(String(data=nested))["a"]["a"]


def test_bounded_json_counts_brackets_outside_strings_only():
    assert nesting_depth('{"a": [1, {"b": "]]]]"}]}') == 3
    assert nesting_depth(r'["\"[[[["]') == 1  # an escaped quote does not end the string
    assert nesting_depth("{'a': '[[['}", quotes="\"'") == 1
    value = bounded_json.loads("[" * 64 + "]" * 64)  # at the bound: read
    for _ in range(63):
        [value] = value
    assert value == []
    with pytest.raises(ValueError, match="nested deeper than 3 levels"):
        bounded_json.loads("[[[[]]]]", max_depth=3)


def test_tick_tracker_counts_gaps_and_completeness():
    tracker = TickTracker()
    for tick in [0, 1, 2, 5, 6, 6, 9]:
        tracker.see(tick)
    assert tracker.summary() == {
        "received": 7, "first_tick": 0, "last_tick": 9, "gaps": 2, "missing": 4, "out_of_order": 1,
        "undecodable": 0,
    }
    assert not tracker.complete_through(9)
    complete = TickTracker()
    for tick in range(10):
        complete.see(tick)
    assert complete.complete_through(9) and not complete.complete_through(10)
