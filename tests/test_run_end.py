"""When the run is over: a terminal bench/run_status, believed once the states have stopped (eh_msgs_util.run_end)."""

import pytest

from eh_msgs_util.run_end import STATES_QUIET_S, TERMINAL_STATES, RunEnd, status_refusal


@pytest.mark.parametrize("status, refusal", [
    ({"state": "finished", "last_tick": 1999}, None),
    ({"state": "stopped", "last_tick": None}, None),
    ({"state": "finished"}, None),
    ([1, 2], "is not a JSON object"),
    ("finished", "is not a JSON object"),
    ({"state": "finished", "last_tick": "x"}, "last_tick must be a whole number or null, got 'x'"),
    ({"state": "finished", "last_tick": True}, "last_tick must be a whole number or null, got True"),
    ({"state": "finished", "last_tick": 12.0}, "last_tick must be a whole number or null, got 12.0"),
])
def test_a_status_the_plant_could_not_have_sent_is_refused_with_the_reason(status, refusal):
    assert status_refusal(status) == refusal


def test_a_terminal_status_ends_the_run_once_no_state_has_come_for_the_quiet_time():
    run_end = RunEnd()
    assert not run_end.over(100.0, 99.9)  # no status yet
    assert not run_end.take({"state": "running"}, 100.0) and run_end.status is None
    assert run_end.take({"state": "finished", "last_tick": 9}, 100.0)
    assert not run_end.over(100.0 + STATES_QUIET_S / 2, 99.99)
    assert run_end.over(100.0 + STATES_QUIET_S, 99.99)
    assert run_end.over(100.0 + STATES_QUIET_S, None)  # no state ever: nothing to wait for


def test_states_that_keep_coming_after_a_terminal_status_keep_the_run_going_and_contradict_it():
    run_end = RunEnd()
    run_end.take({"state": "finished"}, 100.0)  # from anyone on the domain, mid-run
    last_state = 100.0
    for step in range(1, 20):
        now = 100.0 + step * 0.05
        last_state = now - 0.001  # the plant publishes on
        assert not run_end.over(now, last_state)
    assert run_end.contradicted(last_state)
    assert not run_end.contradicted(100.0 + STATES_QUIET_S / 2)
    assert run_end.newly_contradicted(last_state) == "bench/run_status says the run is 'finished', but states keep coming"
    assert run_end.newly_contradicted(last_state) is None  # said once
    run_end.take({"state": "finished", "last_tick": 1999}, 101.0)  # the plant's own, later: the latest counts
    assert run_end.status == {"state": "finished", "last_tick": 1999} and not run_end.contradicted(last_state)
    assert run_end.newly_contradicted(101.0 + 2 * STATES_QUIET_S) is not None  # a new status is judged anew
    assert run_end.over(101.0 + STATES_QUIET_S, last_state)


def test_every_terminal_state_counts():
    for state in TERMINAL_STATES:
        assert RunEnd().take({"state": state}, 0.0)
