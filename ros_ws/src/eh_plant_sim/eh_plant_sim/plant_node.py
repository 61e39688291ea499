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

"""The plant-simulator node: a bench actuator that publishes its state at 1 kHz.

Lockstep (the default): the plant publishes the state of tick k and advances one
tick only when the command answering tick k arrives, so a run does not depend
on how loaded the machine is.

Real time: the node keeps an absolute 1 ms schedule of the monotonic clock. Its
one thread lets the executor take messages until just before each deadline,
spins to it, then holds the newest command it has over the elapsed period, steps
and publishes. (One thread, not a loop thread beside the executor: the executor
can hold the GIL while it waits, which stalled a second thread by tens of ms.) A
command that answers tick k but has not arrived by the deadline of tick k+1 is
late: the older one stays applied, and the tick is counted late.
With every command on time a real-time run equals the lockstep run.

A stall (the process lost its CPU for n ms) overruns deadlines; a tick whose
deadline passed a whole period or more before the loop came to it is *missed*.
``overrun_policy`` says what the plant does with the missed ticks:
``catch_up`` (the default) runs them at once, each sampled and published late, as
the schedule requires; ``skip`` does what a hardware-timed rig does: the physics
advances through the missed periods with the command held, and their samples are
not taken: no state, truth or ``/clock`` goes out for them, only their
``bench/timing`` record, flagged (``overrun`` = ``contract.OVERRUN_SKIPPED``), so
the recording accounts for every period. Either way the missed ticks are counted
(``bench/timing``'s ``overrun``, ``/diagnostics``, ``metrics.json``).

In real time the node asks for SCHED_FIFO (``realtime_priority``, 50 by default;
``eh_msgs_util.realtime``), and records on ``bench/plant_info`` and ``/diagnostics``
what its process got. In lockstep it stays at normal priority: a lockstep plant runs
flat out, and at SCHED_FIFO would take a core from everything else.

In both, time is the plant's: every stamp is ``tick * 1 ms``, and it publishes
``/clock`` every ``CLOCK_EVERY_TICKS`` ticks (100 Hz; no node follows sim time
closer than that, and each message costs every subscriber a wake-up). Per tick it
also publishes the true physical state on ``bench/truth`` (recorded for scoring;
no controller subscribes to it) and what it measured of its own loop on
``bench/timing``, and about once a second loop statistics on ``/diagnostics``.
What happens within a tick (events, sampling, the command held, the step) is
``plant_tick.PlantTick``, which the in-process simulation calls too.

A command answering a tick whose state has not been published yet is refused
and counted (``future_commands`` in ``bench/run_status``); so is a recorder's
progress that claims such a tick (``future_progress``): any node may publish on
``bench/recorder_progress``, and a stray ``2**64 - 1`` there would otherwise end
the lockstep plant's wait for its recorder for the rest of the run, which under
load then lost what the recorder could not keep up with.

The per-tick messages go out as CDR bytes built directly
(``eh_msgs_util.cdr.JointStateCodec``, the same bytes rclpy would serialize) and
commands are read from their CDR the same way: building and converting Python
message objects cost more than the model step itself.

Parameters (ROS 2 parameter file, ``plant: ros__parameters:``): every one is declared,
with a descriptor (``ros2 param describe /plant <name>``: description with the unit,
range, read-only), from :class:`PlantSettings` and the bench's parameter class:

* the node settings (:class:`PlantSettings`): ``bench`` (declared first: it decides
  which model's parameters follow), ``clock_mode``, ``duration_s``, the timeouts, the
  ``events`` list... Read-only but ``inject``, which takes one event at run time,
  applied at the next tick: ``fault=sensor_stuck signal=p1_pa`` or a JSON object
  (``events.parse_injection``);
* the model's parameters, validated by the model; settable at run time except its
  ``startup_only_parameters`` (``ros2 param set /plant supply_pressure_pa 5.0e+06``);
* ``run.*``: the description of the run (what ``eh-bench run`` passes), read-only,
  published on ``bench/run_info``.

A name in the file that nothing declares, a value of the wrong type or out of range
fails start-up naming it. Every change, scheduled or set over ROS, is applied at a
tick boundary and published on ``bench/events`` with its tick.
"""

from __future__ import annotations

import dataclasses
import math
import time
from importlib import import_module
from typing import NamedTuple

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt64

from eh_msgs_util import bounded_json, qos, topics
from eh_msgs_util.cdr import JointStateCodec, deserialize_joint_state, encode_clock
from eh_msgs_util.contract import (
    OVERRUN_CAUGHT_UP,
    OVERRUN_NONE,
    OVERRUN_SKIPPED,
    SOURCE_NONE_YET,
    SOURCE_WATCHDOG,
    ContractError,
    command_layout,
    encode_info,
    state_layout,
    timing_layout,
    truth_layout,
)
from eh_msgs_util.diagnostics import LOOP_TASK, OK, WARN, diagnostic_array, scheduling_summary, status_name
from eh_msgs_util.loop_stats import LoopStats
from eh_msgs_util.node_runtime import ParameterError, run_node
from eh_msgs_util.parameters import ParameterNode, plain_value
from eh_msgs_util.params import param
from eh_msgs_util.realtime import RealtimeSettings, check_cpu_list
from eh_msgs_util.timebase import CLOCK_EVERY_TICKS, ros_duration, TICK_PERIOD_NS, TICK_PERIOD_S
from eh_msgs_util.type_check import TopicTypeWatch

from .command_guard import CommandGuard
from .events import EventError, parse_injection
from .faults import FaultLayer
from .plant_tick import PlantTick
from .registry import PLANTS, make_plant, plant_spec
from .schedule import AbsoluteSchedule

CLOCK_MODES = ("lockstep", "realtime")
OVERRUN_POLICIES = ("catch_up", "skip")
#: The plant's real-time priority unless its parameters say otherwise (ros2_control's default).
DEFAULT_REALTIME_PRIORITY = 50
#: At SCHED_FIFO the plant busy-waits at most this long before each deadline: a quarter
#: of a core. A longer spin at FIFO takes the core from everything else on it.
FIFO_SPIN_MAX_S = 0.25 * TICK_PERIOD_S
WATCHDOG_DEFAULT_S = {"lockstep": 2.0, "realtime": 0.05}
#: Well inside the signal topics' history depth (qos.SIGNAL_HISTORY_DEPTH).
RECORDER_WINDOW_TICKS = 300


@dataclasses.dataclass(frozen=True)
class PlantSettings:
    """The plant node's own settings; the model's parameters are its parameter class's."""

    bench: str = param("valve_cylinder", choices=tuple(sorted(PLANTS)), runtime=False,
                       doc="the plant model (eh_plant_sim.registry); decides which parameters follow")
    preset: str = param("", empty=True, runtime=False, doc="name of the preset the file came from (informational)")
    clock_mode: str = param("lockstep", choices=CLOCK_MODES, runtime=False,
                            doc="lockstep: advance when the command arrives; realtime: an absolute 1 ms schedule")
    duration_s: float = param(0.0, 0.0, math.inf, runtime=False, doc="run length in plant time; 0 runs until stopped")
    wait_for_state_subscribers: int = param(
        1, 0, None, unit="1", runtime=False,
        doc="start only once this many subscribers (controller, recorder) are matched on bench/state")
    start_timeout_s: float = param(60.0, 0.0, math.inf, runtime=False,
                                   doc="give up (exit code 3) if those subscribers do not appear in this time")
    command_timeout_s: float = param(
        10.0, 0.0, math.inf, runtime=False,
        doc="lockstep: end the run as aborted (exit code 4) after this long without any command")
    watchdog_timeout_s: float = param(
        0.0, 0.0, math.inf, runtime=False,
        doc="apply the safe command when no command has come for this long; 0: the mode's default "
            "(lockstep 2 s, real time 0.05 s)")
    # Sleep, do not spin, by default: on a shared 2-core VM a busy process loses its vCPU
    # for ~4 ms several times a second (eh-bench benchmark, row 0), and spinning also
    # takes CPU from the controller and recorder. Set it (e.g. 150e-6) on a quiet
    # machine with spare cores for a tighter wake-up.
    realtime_spin_s: float = param(
        0.0, 0.0, TICK_PERIOD_S, runtime=False,
        doc="real time: busy-wait this long before each deadline instead of sleeping (costs CPU)")
    overrun_policy: str = param(
        "catch_up", choices=OVERRUN_POLICIES, runtime=False,
        doc="real time, ticks whose deadline passed a whole period before the loop came to them: "
            "catch_up runs them at once, each late; skip steps the physics through them with the "
            "command held and publishes only their timing record, flagged (a hardware-timed rig)")
    out_of_range_commands: str = param(
        "clamp", choices=CommandGuard.POLICIES, runtime=False,
        doc="what a finite command beyond the actuator's limits becomes: clamped, or the safe command")
    wait_for_recorder: bool = param(
        False, runtime=False,
        doc=f"lockstep: never run more than {RECORDER_WINDOW_TICKS} ticks ahead of the recorder's progress")
    events: str = param("", empty=True, runtime=False,
                        doc="JSON list of scheduled events: parameter changes and faults (docs/faults.md)")
    inject: str = param("", empty=True,
                        doc="set at run time to one event, applied at the next tick: "
                            "'fault=sensor_stuck signal=p1_pa' or a JSON object (docs/faults.md)")


#: What the run's description (``run.*``) says in ``ros2 param describe``.
RUN_DESCRIPTION = "description of the run (eh-bench run passes it), published on bench/run_info"
POLL_PERIOD_S = 0.02
#: Subscriber counts unchanged this long before a run starts (see PlantNode._ready).
START_SETTLE_S = 0.1
DIAGNOSTICS_PERIOD_S = 1.0
IDLE_SPIN_TIMEOUT_S = 0.05
#: How long the plant waits at the end for subscribers (the recorder) to confirm
#: its last messages; on a loaded machine a recorder can be seconds behind.
FLUSH_TIMEOUT_S = 10.0
#: What one EventsExecutor.spin_once costs beyond its timeout (measured: ~0.1 ms).
SPIN_ONCE_OVERHEAD_NS = 100_000
#: Share of late commands above which the plant's diagnostics say WARN.
LATE_SHARE_WARN = 0.01

EXIT_OK, EXIT_START_TIMEOUT, EXIT_COMMAND_TIMEOUT = 0, 3, 4


class TickRecord(NamedTuple):
    """What the plant did over one period, for bench/timing."""

    woke_ns: int
    deadline_ns: int
    applied_tick: int | None
    latency_ns: int | None
    command: float
    source: int
    late: bool
    overrun: int = OVERRUN_NONE


def _json_list(name: str, text: str) -> list:
    if not text.strip():
        return []
    try:
        value = bounded_json.loads(text)
    except ValueError as exc:
        raise ParameterError(f"{name}: {exc}") from None
    if not isinstance(value, list):
        raise ParameterError(f"{name}: expected a JSON list of events, got {type(value).__name__}")
    return value


def unflatten(mapping: dict) -> dict:
    nested: dict = {}
    for name, value in mapping.items():
        *parents, leaf = name.split(".")
        level = nested
        for part in parents:
            level = level.setdefault(part, {})
        level[leaf] = value
    return nested


class PlantNode(ParameterNode):
    runtime_hint = "during a run the model's parameters and 'inject' can change"

    def __init__(self) -> None:
        super().__init__("plant")
        try:
            settings = PlantSettings(**self.declare_fields(PlantSettings))
            realtime = RealtimeSettings(**self.declare_fields(
                RealtimeSettings, defaults={"realtime_priority": DEFAULT_REALTIME_PRIORITY}))
            check_cpu_list(realtime.cpu_affinity)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        if (settings.clock_mode == "realtime" and realtime.realtime_priority > 0
                and settings.realtime_spin_s > FIFO_SPIN_MAX_S):
            raise ParameterError(
                f"realtime_spin_s = {settings.realtime_spin_s:g} s with realtime_priority "
                f"{realtime.realtime_priority}: at SCHED_FIFO the plant busy-waits at most "
                f"{FIFO_SPIN_MAX_S:g} s of each {TICK_PERIOD_S:g} s tick (a longer spin takes the core from "
                f"everything else on it); lower realtime_spin_s or set realtime_priority 0")
        self._realtime_request = realtime
        self._scheduling: dict | None = None
        self._fifo_guard = None
        spec = plant_spec(settings.bench)
        module = import_module(spec.module)
        model_values = self.declare_fields(
            getattr(module, spec.params_class),
            startup_only=getattr(getattr(module, spec.model_class), "startup_only_parameters", ()),
        )
        run_values = self.declare_group("run", RUN_DESCRIPTION)
        self.finish_declaring()
        self._settings = settings
        try:
            self._core = PlantTick(FaultLayer(make_plant(settings.bench, model_values)),
                                   _json_list("events", settings.events), settings.out_of_range_commands)
        except (TypeError, ValueError) as exc:
            raise ParameterError(str(exc)) from None
        self._model = self._core.model
        self._guard = self._core.guard
        self._core.warm_up()
        self._model_parameter_names = frozenset(model_values)
        self._run_info = unflatten(run_values)
        self._run_info.setdefault("clock_mode", settings.clock_mode)

        self._state_layout = state_layout(self._model.signal_names)
        self._command_layout = command_layout(self._model.command_name)
        self._state_codec = JointStateCodec(self._state_layout.names)
        self._command_codec = JointStateCodec(self._command_layout.names)
        self._truth_codec = JointStateCodec(truth_layout(self._model.truth_names).names)
        self._watchdog_s = settings.watchdog_timeout_s or WATCHDOG_DEFAULT_S[settings.clock_mode]
        self._watchdog_timeout_ns = int(self._watchdog_s * 1e9)
        self._watchdog_since: int | None = None
        self._watchdog_trips = 0
        duration = settings.duration_s
        self._end_tick = round(duration / TICK_PERIOD_S) if duration > 0 else None

        self._timing_codec = JointStateCodec(timing_layout().names)
        self._realtime = settings.clock_mode == "realtime"
        self._state_pub = self.create_publisher(JointState, topics.STATE, qos.SIGNAL_QOS)
        self._timing_pub = self.create_publisher(JointState, topics.TIMING, qos.SIGNAL_QOS)
        self._truth_pub = self.create_publisher(JointState, topics.TRUTH, qos.SIGNAL_QOS)
        self._diagnostics_pub = self.create_publisher(
            DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS_QOS
        )
        self._clock_pub = self.create_publisher(Clock, topics.CLOCK, qos.CLOCK_QOS)
        self._plant_info_pub = self.create_publisher(String, topics.PLANT_INFO, qos.LATCHED_QOS)
        self._run_info_pub = self.create_publisher(String, topics.RUN_INFO, qos.LATCHED_QOS)
        self._status_pub = self.create_publisher(String, topics.RUN_STATUS, qos.LATCHED_QOS)
        self._events_pub = self.create_publisher(String, topics.EVENTS, qos.EVENTS_QOS)
        self._command_sub = self.create_subscription(
            JointState, topics.COMMAND, self._on_command, qos.SIGNAL_QOS, raw=True
        )
        self._command_type_watch = TopicTypeWatch(self, topics.COMMAND, "sensor_msgs/msg/JointState",
                                                  sole_publisher="the controller")
        # Another clock on this one's topic (a simulator, or a bench whose clock is not remapped
        # into its namespace) would mix into the controller's sim time and the bag. Seldom
        # checked: the graph query runs on the loop's thread.
        self._clock_watch = TopicTypeWatch(self, topics.CLOCK, "rosgraph_msgs/msg/Clock", period_s=5.0,
                                           sole_publisher="the plant")
        self._recorder_tick = -1
        self._held_for_recorder = False
        self._held_record: TickRecord | None = None
        if settings.wait_for_recorder:
            self._progress_sub = self.create_subscription(
                UInt64, topics.RECORDER_PROGRESS, self._on_recorder_progress, qos.SIGNAL_QOS
            )

        self._running = False
        self._start_counts: tuple[tuple[int, ...], float] | None = None
        self._finishing = False
        self._done = False
        self._exit_code = EXIT_OK
        self._rejected: set[str] = set()
        self._stale_commands = 0
        self._future_commands = 0
        self._future_progress = 0
        self._created = time.monotonic()
        self._last_progress = self._created
        self._last_command_at = self._created
        # Newest command: (answered tick, value, arrival in monotonic ns). Written by
        # the executor thread, read by the real-time loop; one tuple, so one assignment.
        self._latest_command: tuple[int, float, int] | None = None
        self._published_ns: dict[int, int] = {}
        self._start_ns = 0
        self._stats = LoopStats()
        self._schedule = AbsoluteSchedule(TICK_PERIOD_NS, spin_ns=int(settings.realtime_spin_s * 1e9))
        self._skip_overruns = settings.overrun_policy == "skip"
        self._missed_ticks = 0
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._poll = self.create_timer(POLL_PERIOD_S, self._on_poll, clock=steady)
        self._diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD_S, self._on_diagnostics_timer, clock=steady
        )
        self._start_due = False
        self._diagnostics_due = False
        self.get_logger().info(
            f"bench {settings.bench} ({settings.preset or 'parameters as given'}), "
            f"{settings.clock_mode}, duration "
            f"{'unlimited' if self._end_tick is None else f'{duration:g} s'}; waiting for "
            f"{settings.wait_for_state_subscribers} state subscriber(s)"
        )

    # -- lifecycle -------------------------------------------------------------
    def realtime_settings(self) -> RealtimeSettings:
        """What ``run_node`` applies (``eh_msgs_util.realtime``): in lockstep, no priority."""
        if self._realtime:
            return self._realtime_request
        return dataclasses.replace(self._realtime_request, realtime_priority=0)

    def realtime_applied(self, record: dict, guard) -> None:
        """What the process got; published in bench/plant_info and /diagnostics."""
        self._scheduling = record
        self._fifo_guard = guard

    def finished(self) -> bool:
        return self._done

    def exit_code(self) -> int:
        return self._exit_code

    def close(self) -> None:
        if self._running:
            self._running = False
            self._publish_status("stopped")
            self._flush(timeout_s=2.0)

    def _on_poll(self) -> None:
        now = time.monotonic()
        self._command_type_watch.check(now)
        self._clock_watch.check(now)
        if self._done or self._finishing:
            return
        if not self._running:
            if self._start_due:
                pass
            elif self._ready():
                # Started by the loop (after_spin), not here: this callback runs inside a spin
                # that goes on for up to IDLE_SPIN_TIMEOUT_S, which a real-time start would lose.
                self._start_due = True
            elif now - self._created > self._settings.start_timeout_s:
                self.get_logger().error(
                    f"no controller after {self._settings.start_timeout_s:g} s: "
                    f"{self._state_pub.get_subscription_count()} state subscriber(s), "
                    f"{self._command_sub.get_publisher_count()} command publisher(s)"
                )
                self._finish("aborted", EXIT_START_TIMEOUT)
        elif not self._realtime:
            # Held for the recorder, no state is out, so no command is due: the recorder is late.
            if self._held_for_recorder:
                if now - self._last_progress > self._settings.command_timeout_s:
                    self.get_logger().error(
                        f"the recorder reported nothing for {self._settings.command_timeout_s:g} s "
                        f"(it holds up to tick {self._recorder_tick}); stopping the run"
                    )
                    self._finish("aborted", EXIT_COMMAND_TIMEOUT)
            elif now - self._last_command_at > self._settings.command_timeout_s:
                self.get_logger().error(
                    f"no command for {self._settings.command_timeout_s:g} s (tick {self._tick}); "
                    "stopping the run"
                )
                self._finish("aborted", EXIT_COMMAND_TIMEOUT)
            elif now - self._last_progress > self._watchdog_s:
                now_ns = time.monotonic_ns()
                self._advance(now_ns, now_ns, watchdog=True)

    def _ready(self) -> bool:
        """The subscribers are there, and discovery has settled.

        A subscriber's topics are matched one by one: a recorder can be matched on the
        state and not yet on ``bench/timing`` or ``/clock``, whose first messages it
        would then miss (volatile topics keep nothing for late joiners). So the run
        starts once the subscriber counts of all per-tick topics have not changed for
        ``START_SETTLE_S``.
        """
        wanted = self._settings.wait_for_state_subscribers
        ready = self._state_pub.get_subscription_count() >= wanted and (
            wanted == 0 or self._command_sub.get_publisher_count() >= 1
        )
        if not ready or wanted == 0:
            self._start_counts = None
            return ready
        if self._settings.wait_for_recorder and (
            self._timing_pub.get_subscription_count() < 1 or self._truth_pub.get_subscription_count() < 1
        ):
            return False
        counts = tuple(
            publisher.get_subscription_count()
            for publisher in (self._state_pub, self._timing_pub, self._truth_pub, self._clock_pub)
        )
        now = time.monotonic()
        if self._start_counts is None or self._start_counts[0] != counts:
            self._start_counts = (counts, now)
            return False
        return now - self._start_counts[1] >= START_SETTLE_S

    def _start(self) -> None:
        self._plant_info_pub.publish(encode_info(self._plant_info()))
        self._run_info_pub.publish(encode_info(self._run_info))
        self._running = True
        self._publish_status("running")
        # the wait for a command begins with the first state, however long the subscribers took
        self._last_progress = self._last_command_at = time.monotonic()
        self.get_logger().info("subscribers matched; starting at tick 0")
        self._start_ns = time.monotonic_ns()
        self._apply_due_events()
        self._schedule.start(self._start_ns)
        self._publish_state()

    def _finish(self, state: str, code: int) -> None:
        self._finishing = True
        # The last period's summary, delivered before the final status (after which the recorder
        # closes): every bag holds the loop's diagnostics, however short the run.
        self._publish_diagnostics()
        self._diagnostics_pub.wait_for_all_acked(timeout=ros_duration(FLUSH_TIMEOUT_S))
        self._running = False
        self._publish_status(state)
        self._exit_code = code
        self._flush()
        self._done = True
        if state == "finished":
            self.get_logger().info(
                f"finished after {self._tick} ticks ({self._tick * TICK_PERIOD_S:g} s simulated); "
                f"commands rejected: {self._guard.summary()}, stale: {self._stale_commands}, "
                f"future: {self._future_commands}, future recorder progress: {self._future_progress}, "
                f"late: {self._stats.total_late}"
            )

    def _flush(self, timeout_s: float = FLUSH_TIMEOUT_S) -> None:
        """Wait until every subscriber has what was published.

        A sample the process takes with it when it exits is lost, and the last one is the
        run's final status.
        """
        for publisher in (self._state_pub, self._timing_pub, self._truth_pub, self._clock_pub,
                          self._events_pub, self._status_pub):
            if not publisher.wait_for_all_acked(timeout=ros_duration(timeout_s)):
                self.get_logger().warning(
                    f"{publisher.topic_name}: not every subscriber confirmed the last messages "
                    f"within {timeout_s:g} s"
                )

    # -- the loop ----------------------------------------------------------------
    @property
    def _tick(self) -> int:
        """The tick whose state was published last (the one a command must answer)."""
        return self._core.tick

    def _on_command(self, data: bytes) -> None:
        arrived_ns = time.monotonic_ns()
        decoded = self._command_codec.decode(data)
        if decoded is None:  # not in the bench's own form: the contract says what is wrong
            try:
                sample = self._command_layout.decode(deserialize_joint_state(data, "command"))
            except ContractError as exc:
                self._log_rejected(exc)
                return
            tick, value = sample.tick, sample.values[0]
        else:
            tick, value = decoded[0], decoded[2][0]
        if not self._running or tick > self._tick:
            # A command can only answer a state that was published. One naming a later
            # tick (a stray `ros2 topic pub`, a corrupt tick) would otherwise hold the
            # newest slot and lock the real controller out for the rest of the run.
            self._future_commands += 1
            if self._running and self._future_commands == 1:
                self.get_logger().warning(
                    f"rejected a command for tick {tick}, which has not been published yet "
                    f"(the current tick is {self._tick}); further ones are counted in bench/run_status"
                )
            return
        self._last_command_at = arrived_ns * 1e-9
        if self._realtime:
            latest = self._latest_command
            if latest is None or tick > latest[0]:
                self._latest_command = (tick, value, arrived_ns)
            else:
                self._stale_commands += 1
            return
        if tick != self._tick:
            self._stale_commands += 1
            return
        self._latest_command = (tick, value, arrived_ns)
        self._advance(arrived_ns, arrived_ns)

    def _advance(self, woke_ns: int, deadline_ns: int, watchdog: bool = False,
                 overrun: int = OVERRUN_NONE) -> None:
        """Hold a command over the period just ended, step, publish the next state.

        The command is the newest one received, passed through the guard, unless
        the watchdog has tripped (no command within ``watchdog_timeout_s``): then
        the safe command. ``overrun``: the next tick was missed (``contract.OVERRUN_*``);
        a skipped one gets its timing record only.
        """
        latest = self._latest_command
        applied_tick, latency_ns = None, None
        if latest is not None:
            answered, value, arrived_ns = latest
            watchdog = watchdog or (
                self._realtime and woke_ns - arrived_ns > self._watchdog_timeout_ns
            )
        elif self._realtime and woke_ns - self._start_ns > self._watchdog_timeout_ns:
            watchdog = True
        tick = self._tick
        if watchdog:
            self._trip_watchdog()
            command, source = self._core.hold_safe(), SOURCE_WATCHDOG
        elif latest is None:
            command, source = self._core.hold_safe(), SOURCE_NONE_YET
        else:
            self._clear_watchdog()
            command, source = self._core.hold(value)
            if self._guard.last_event:
                self.get_logger().warning(
                    f"tick {answered}: {self._guard.last_event}", throttle_duration_sec=1.0
                )
            applied_tick = answered
            published_ns = self._published_ns.get(answered)
            latency_ns = arrived_ns - published_ns if published_ns is not None else None
        record = TickRecord(woke_ns, deadline_ns, applied_tick, latency_ns, command, source,
                            late=applied_tick != tick, overrun=overrun)
        self._last_progress = time.monotonic()
        self._apply_due_events()
        if self._end_tick is not None and self._tick >= self._end_tick:
            self._finish("finished", EXIT_OK)
        elif (
            not self._realtime
            and self._settings.wait_for_recorder
            and self._tick - self._recorder_tick > RECORDER_WINDOW_TICKS
        ):
            self._held_for_recorder = True
            self._held_record = record
        elif overrun == OVERRUN_SKIPPED:
            self._publish_skipped(record)
        else:
            self._publish_state(record)

    def _apply_due_events(self) -> None:
        """Apply the events due at the current tick, before its state is measured."""
        records = self._core.apply_due_events()
        for record in records:
            record["stamp_ns"] = self._tick * TICK_PERIOD_NS
            self._events_pub.publish(encode_info(record))
            if record["action"] == "skipped":
                self.get_logger().warning(f"tick {self._tick}: event skipped: {record['reason']}")
                continue
            self.get_logger().info(
                f"tick {self._tick}: {record['action']} {record.get('kind') or ''} "
                f"{record.get('target') or ''} = {record.get('value')!r} "
                f"(was {record.get('previous')!r})"
            )
        changed = [record for record in records if record["action"] == "set"]
        if changed:
            self._plant_info_pub.publish(encode_info(self._plant_info()))
            # the parameters say what acts now, whether set over ROS or by a scheduled event
            current = self._model.params.to_mapping()
            self.report_parameters({record["target"]: current[record["target"]] for record in changed
                                    if record["target"] in self._model_parameter_names})

    def accept_parameters(self, parameters) -> SetParametersResult:
        """Run-time changes: model parameters and ``inject`` become events at the next tick.

        Declared names of the right type and range only (``ParameterNode`` refused the
        rest); the model checks the change against its other parameters now.
        """
        changes, injected = {}, []
        for parameter in parameters:
            name = parameter.name
            if name in self._model_parameter_names:
                changes[name] = plain_value(parameter.value)
            elif name == "inject":
                if parameter.value:
                    injected.append(parameter.value)
            else:
                return SetParametersResult(
                    successful=False, reason=f"{name} only takes effect at start-up; {self.runtime_hint}"
                )
        at_s = (self._tick + 1) * TICK_PERIOD_S
        events = []
        try:
            if changes:
                events.append({"time_s": at_s, "set": changes})
            for text in injected:
                event = parse_injection(text)
                event.setdefault("time_s", at_s)
                if isinstance(event["time_s"], bool) or not isinstance(event["time_s"], (int, float)):
                    raise EventError(f"inject: time_s must be a number of seconds, got {event['time_s']!r}")
                event["time_s"] = max(float(event["time_s"]), at_s)
                events.append(event)
            for event in events:  # check them all before scheduling any
                self._core.scheduler.check(event)
            for event in events:
                self._core.schedule(event)
        except (EventError, ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _trip_watchdog(self) -> None:
        if self._watchdog_since is None:
            self._watchdog_since = self._tick
            self._watchdog_trips += 1
            self.get_logger().warning(
                f"watchdog: no command within {self._watchdog_s:g} s at tick "
                f"{self._tick}; applying the safe command {self._model.safe_command:g} "
                f"{self._model.command_name} until commands return"
            )

    def _clear_watchdog(self) -> None:
        if self._watchdog_since is not None:
            self.get_logger().info(
                f"watchdog: commands returned at tick {self._tick} after "
                f"{self._tick - self._watchdog_since} tick(s) on the safe command"
            )
            self._watchdog_since = None

    def spin_timeout_s(self) -> float:
        """How long the executor may wait for messages before the node needs the thread."""
        if not (self._realtime and self._running):
            return IDLE_SPIN_TIMEOUT_S
        wait_ns = (
            self._schedule.deadline_ns(self._tick + 1)
            - time.monotonic_ns()
            - self._schedule.spin_ns
            - SPIN_ONCE_OVERHEAD_NS
        )
        return max(wait_ns, 0) * 1e-9

    def after_spin(self) -> None:
        """Real time: at the deadline, advance one tick (the executor runs between ticks).

        Also where the run starts, and where a real-time plant publishes its diagnostics:
        right after a tick, in the slack before the next deadline.
        """
        if self._start_due:
            self._start_due = False
            if not (self._running or self._done or self._finishing):
                self._start()
            return
        if not (self._realtime and self._running):
            return
        deadline_ns = self._schedule.deadline_ns(self._tick + 1)
        if time.monotonic_ns() < deadline_ns - self._schedule.spin_ns - SPIN_ONCE_OVERHEAD_NS:
            return
        woke_ns = self._schedule.wait_for(self._tick + 1)
        behind = (woke_ns - deadline_ns) // TICK_PERIOD_NS  # whole periods past the deadline: missed ticks
        if behind <= 0:
            self._advance(woke_ns, deadline_ns)
        elif not self._skip_overruns:  # catch_up: this one now, the next ones at once, each late
            self._missed_ticks += 1
            self._advance(woke_ns, deadline_ns, overrun=OVERRUN_CAUGHT_UP)
        else:  # skip: step through the missed periods with the command held, then sample the current one
            for _ in range(behind):
                self._missed_ticks += 1
                self._advance(woke_ns, self._schedule.deadline_ns(self._tick + 1), overrun=OVERRUN_SKIPPED)
                if not self._running:
                    return
            self._advance(woke_ns, self._schedule.deadline_ns(self._tick + 1))
        if self._diagnostics_due:
            self._diagnostics_due = False
            self._publish_diagnostics()

    def _on_recorder_progress(self, msg: UInt64) -> None:
        held = int(msg.data)
        if held > self._tick:  # no recorder holds a state that was not published
            self._future_progress += 1
            if self._future_progress == 1:
                self.get_logger().warning(
                    f"rejected recorder progress up to tick {held}, which has not been published yet "
                    f"(the current tick is {self._tick}); further ones are counted in bench/run_status"
                )
            return
        self._recorder_tick = max(self._recorder_tick, held)
        if self._held_for_recorder and self._tick - self._recorder_tick <= RECORDER_WINDOW_TICKS:
            self._held_for_recorder = False
            # the state goes out now: from now on a command is due
            self._last_progress = self._last_command_at = time.monotonic()
            self._publish_state(self._held_record)

    def _publish_state(self, record: TickRecord | None = None) -> None:
        """Publish the state of the current tick, then its timing record, the truth, and /clock when due.

        The state goes first: the controller waits for it. The timing record is that of
        the period that led to the state.
        """
        tick = self._tick
        stamp_ns = tick * TICK_PERIOD_NS
        readings, truth = self._core.sample()
        self._state_pub.publish(self._state_codec.encode(tick, stamp_ns, readings))
        published_ns = time.monotonic_ns()
        published = self._published_ns
        previous_ns = published.get(tick - 1)
        published[tick] = published_ns
        published.pop(tick - 1000, None)
        if record is None:  # tick 0: nothing applied yet
            record = TickRecord(published_ns, published_ns, None, None, math.nan, SOURCE_NONE_YET, False)
        woke_ns, deadline_ns, applied_tick, latency_ns, command, source, late, overrun = record
        execution_s = (published_ns - woke_ns) * 1e-9
        self._timing_pub.publish(
            self._timing_codec.encode(
                tick,
                stamp_ns,
                (
                    (published_ns - self._start_ns) * 1e-9,
                    (woke_ns - deadline_ns) * 1e-9 if self._realtime else 0.0,
                    execution_s,
                    float(applied_tick) if applied_tick is not None else math.nan,
                    latency_ns * 1e-9 if latency_ns is not None else math.nan,
                    command,
                    float(source),
                    float(overrun),
                ),
            )
        )
        self._truth_pub.publish(self._truth_codec.encode(tick, stamp_ns, truth.tolist()))
        if tick % CLOCK_EVERY_TICKS == 0:
            self._clock_pub.publish(encode_clock(stamp_ns))
        period_s = (published_ns - previous_ns) * 1e-9 if previous_ns is not None else None
        self._stats.add(period_s, execution_s, late and tick > 1)

    def _publish_skipped(self, record: TickRecord) -> None:
        """A missed tick under ``overrun_policy: skip``: no sample, only its timing record, flagged.

        ``wall_time_s`` and ``execution_time_s`` are NaN: no state went out.
        """
        tick = self._tick
        woke_ns, deadline_ns, applied_tick, latency_ns, command, source, _late, overrun = record
        self._timing_pub.publish(
            self._timing_codec.encode(
                tick,
                tick * TICK_PERIOD_NS,
                (
                    math.nan,
                    (woke_ns - deadline_ns) * 1e-9,
                    math.nan,
                    float(applied_tick) if applied_tick is not None else math.nan,
                    latency_ns * 1e-9 if latency_ns is not None else math.nan,
                    command,
                    float(source),
                    float(overrun),
                ),
            )
        )

    def _on_diagnostics_timer(self) -> None:
        if self._realtime and self._running:
            self._diagnostics_due = True  # after the next tick (after_spin)
        else:
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        if not self._running:
            return
        loop_figures = self._stats.take_summary(TICK_PERIOD_S)
        late_share = loop_figures["late_commands"] / loop_figures["ticks"] if loop_figures["ticks"] else 0.0
        level, message = (WARN, "late commands") if late_share > LATE_SHARE_WARN else (OK, "running")
        if self._watchdog_since is not None:
            level, message = WARN, f"watchdog: safe command since tick {self._watchdog_since}"
        summary: dict[str, object] = dict(loop_figures)  # the loop's numbers, then modes and policies as text
        summary["watchdog_trips"] = self._watchdog_trips
        summary.update({f"commands_{k}": v for k, v in self._guard.counts().items()})
        summary["clock_mode"] = self._settings.clock_mode
        summary["tick"] = self._tick
        summary["missed_ticks_total"] = self._missed_ticks
        summary["overrun_policy"] = self._settings.overrun_policy
        summary.update(scheduling_summary(self._scheduling, self._fifo_guard))
        self._diagnostics_pub.publish(
            diagnostic_array(time.time_ns(), status_name(self, LOOP_TASK), self._model.bench, level, message, summary)
        )

    def _log_rejected(self, exc: ContractError) -> None:
        text = str(exc)
        if text not in self._rejected:
            self._rejected.add(text)
            self.get_logger().error(f"rejected a message on {topics.COMMAND}: {text}")

    def _publish_status(self, state: str) -> None:
        status: dict[str, object] = {"state": state, "last_tick": self._tick - 1 if state != "running" else None}
        status["commands_rejected"] = self._guard.counts()
        status["stale_commands"] = self._stale_commands
        status["future_commands"] = self._future_commands
        status["future_progress"] = self._future_progress
        status["watchdog_trips"] = self._watchdog_trips
        status["missed_ticks"] = self._missed_ticks
        status["fifo_pauses"] = self._fifo_guard.pauses if self._fifo_guard is not None else 0
        self._status_pub.publish(encode_info(status))

    def _plant_info(self) -> dict:
        model = self._model
        return {
            "bench": model.bench,
            "preset": self._settings.preset,
            "signal_names": list(model.signal_names),
            "truth_names": list(model.truth_names),
            "command_name": model.command_name,
            "command_limits": list(model.command_limits),
            "safe_command": model.safe_command,
            "tick_period_s": TICK_PERIOD_S,
            "parameters": model.params.to_mapping(),
            "overrun_policy": self._settings.overrun_policy,
            "scheduling": self._scheduling,
        }


def main(args=None) -> int:
    return run_node(PlantNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
