"""When the run is over: a terminal bench/run_status, believed once the states have stopped (eh_msgs_util.run_end)."""

import pytest

from eh_msgs_util.run_end import STATES_QUIET_S, TERMINAL_STATES, RunEnd, status_refusal


@pytest.mark.parametrize("status, refusal", [
    ({"state": "finished", "last_tick": 1999}, None),
    ({"state": "aborted", "last_tick": -1}, None),
    ({"state": "running", "last_tick": None}, None),
    ({"state": "running"}, None),
    ({"state": "stopped", "last_tick": None}, "is 'stopped' but names no last_tick"),
    ({"state": "finished"}, "is 'finished' but names no last_tick"),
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


def test_before_the_first_state_only_an_end_before_tick_0_is_believed():
    never_started = RunEnd()  # the plant gave up waiting for a controller
    never_started.take({"state": "aborted", "last_tick": -1}, 100.0)
    assert not never_started.over(100.0 + STATES_QUIET_S / 2, None)
    assert never_started.over(100.0 + STATES_QUIET_S, None)
    assert never_started.refute(None) is None
    elsewhere = RunEnd()  # another run's (or nobody's) end, heard before this run's first state
    elsewhere.take({"state": "finished", "last_tick": 5}, 100.0)
    assert elsewhere.unseen(None) and not elsewhere.over(1000.0, None)
    assert elsewhere.refute(None) == "bench/run_status says the run is 'finished' after tick 5, but no state has arrived"
    assert elsewhere.refute(None) is None and elsewhere.status is not None  # said once, and kept
    # this run's states come for the quiet time: refuted like any other, and dropped
    assert not elsewhere.unseen(1000.0) and not elsewhere.over(1000.0, 1000.0)
    assert elsewhere.refute(1000.0) == "bench/run_status says the run is 'finished' after tick 5, but states keep coming"
    assert elsewhere.status is None and not elsewhere.over(2000.0, 1000.0)


def test_states_that_keep_coming_after_a_terminal_status_refute_it_and_a_later_pause_cannot_revive_it():
    run_end = RunEnd()
    run_end.take({"state": "finished", "last_tick": 5}, 100.0)  # from anyone on the domain, mid-run
    last_state = 100.0
    for step in range(1, 5):
        now = 100.0 + step * 0.05
        last_state = now - 0.001  # the plant publishes on
        assert not run_end.over(now, last_state)
        assert run_end.refute(last_state) is None  # not yet outlasted by the quiet time
    last_state = 100.0 + STATES_QUIET_S + 0.01
    assert run_end.contradicted(last_state)
    assert run_end.refute(last_state) == "bench/run_status says the run is 'finished' after tick 5, but states keep coming"
    assert run_end.status is None and run_end.refute(last_state) is None
    # a pause of the states (a loaded machine) long after it: the stray status is gone, the run goes on
    assert not run_end.over(last_state + 10 * STATES_QUIET_S, last_state)
    # the plant's own status, later: believed once its states have stopped
    run_end.take({"state": "finished", "last_tick": 1999}, 102.0)
    assert not run_end.over(102.0 + STATES_QUIET_S / 2, 101.999)
    assert run_end.over(102.0 + STATES_QUIET_S, 101.999)
    assert run_end.refute(101.999) is None and run_end.status == {"state": "finished", "last_tick": 1999}


def test_every_terminal_state_counts():
    for state in TERMINAL_STATES:
        assert RunEnd().take({"state": state, "last_tick": 3}, 0.0)
