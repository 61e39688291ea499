# Copyright 2026 eh-bench maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""When the plant's run is over, for the nodes that end with it (the recorder, the controller).

The plant says so on ``bench/run_status`` (``{"state": "finished", "last_tick": N, ...}``).
Any node on the domain can publish there too, and a recorder that believed a
stray ``{"state": "finished"}`` closed its bag while the run went on: the rest of
the run was lost. Only the plant publishes states, and a plant whose run is over
has stopped them. So a terminal status is believed once no state has arrived for
:data:`STATES_QUIET_S` after it. One that states outlast by that time is
dropped: the run goes on, and a later pause in the states cannot make it true.

Before the first state, a terminal status that names a published tick
(``last_tick`` >= 0) is not believed at all: it speaks of states this node never
got, so of another run (a plant still flushing its latched status) or of nobody.
Believing it closed a recorder started before its plant, which then lost the
whole run. The plant's own end before tick 0 (no controller came) says
``last_tick: -1`` and is believed. Every terminal status the plant sends names
its last tick, so one without is refused.
"""

from __future__ import annotations

#: The states a run ends in (``bench/run_status``'s ``state``).
TERMINAL_STATES = ("finished", "aborted", "stopped")
#: How long the states must have stopped before a terminal status is believed:
#: far more than a tick, and than the pauses of a loaded machine's loop (tens of ms).
STATES_QUIET_S = 0.25


def status_refusal(status: object) -> str | None:
    """Why a decoded ``bench/run_status`` is not one the plant could have sent; None if it could be."""
    if not isinstance(status, dict):
        return "is not a JSON object"
    last_tick = status.get("last_tick")
    if last_tick is not None and (isinstance(last_tick, bool) or not isinstance(last_tick, int)):
        return f"last_tick must be a whole number or null, got {last_tick!r}"
    if last_tick is None and status.get("state") in TERMINAL_STATES:
        return f"is {status.get('state')!r} but names no last_tick"
    return None


class RunEnd:
    """The terminal run status not yet refuted by the states, and whether they confirm that the run is over."""

    def __init__(self, quiet_s: float = STATES_QUIET_S) -> None:
        self.quiet_s = quiet_s
        self.status: dict | None = None
        self.status_at_s = 0.0
        self._unseen_said = False

    def take(self, status: dict, now_s: float) -> bool:
        """Note a (checked) status received at ``now_s``; whether it is terminal."""
        if status.get("state") not in TERMINAL_STATES:
            return False
        self.status, self.status_at_s = status, now_s
        self._unseen_said = False
        return True

    def over(self, now_s: float, last_state_s: float | None) -> bool:
        """Whether a terminal status came and no state has arrived for ``quiet_s`` since it and since the last.

        ``last_state_s`` None: no state has arrived yet.
        """
        if self.status is None or self.unseen(last_state_s):
            return False
        quiet_from = self.status_at_s if last_state_s is None else max(self.status_at_s, last_state_s)
        return now_s - quiet_from >= self.quiet_s

    def unseen(self, last_state_s: float | None) -> bool:
        """Whether the terminal status names a published tick, and no state has arrived: not this node's run."""
        if self.status is None or last_state_s is not None:
            return False
        last_tick = self.status.get("last_tick")
        return isinstance(last_tick, int) and last_tick >= 0

    def contradicted(self, last_state_s: float | None) -> bool:
        """Whether states kept coming for ``quiet_s`` after the terminal status: it was not the plant's last word."""
        return self.status is not None and last_state_s is not None and last_state_s - self.status_at_s > self.quiet_s

    def refute(self, last_state_s: float | None) -> str | None:
        """What to say when the states refute the terminal status; else None.

        A contradicted status is dropped, so that a later pause in the states (a loaded
        machine's) cannot make it true after all; an unseen one is said once and kept,
        until this run's states contradict it too.
        """
        status = self.status
        if status is None:
            return None
        if self.contradicted(last_state_s):
            self.status = None
            return f"{_says(status)}, but states keep coming"
        if self.unseen(last_state_s) and not self._unseen_said:
            self._unseen_said = True
            return f"{_says(status)}, but no state has arrived"
        return None  # the controller asks at every state: no text built for nothing


def _says(status: dict) -> str:
    return f"bench/run_status says the run is {status.get('state')!r} after tick {status.get('last_tick')}"
